// Multi-level traversability on the simulator's full garage: scans taken by a VLP-16-like lidar (the
// simulator's own ray caster and lidar geometry) along each ramp, from its lower floor up to the next, make a
// traversability graph in which A* joins the two floors by way of the ramp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "server/explore/graph/nav_graph.hpp"
#include "sim/lidar/ray_caster.hpp"
#include "sim/lidar/spinning_lidar.hpp"
#include "sim/world/world_factory.hpp"

namespace muitare::explore {
namespace {

constexpr double kSensorHeightM = 0.72;  // the simulator's lidar above the ground

// One scan in the sensor frame from T_W_S (ray cast on the world's mesh).
std::vector<Eigen::Vector3f> scan(const sim::RayCaster& rc, const sim::SpinningLidar& lidar, const Eigen::Isometry3d& T_W_S) {
  std::vector<Eigen::Vector3f> pts;
  const Eigen::Matrix3f R = T_W_S.linear().cast<float>();
  const Eigen::Vector3f o = T_W_S.translation().cast<float>();
  std::vector<float> d(lidar.channels());
  std::vector<Eigen::Vector3f> dirs_W(lidar.channels());
  for (int c = 0; c < lidar.columns(); ++c) {
    const Eigen::Vector3f* dirs = lidar.column_directions(c);
    for (int r = 0; r < lidar.channels(); ++r) dirs_W[r] = R * dirs[r];
    rc.cast_distances(o, dirs_W.data(), lidar.channels(), 0.3f, 60.f, d.data());
    for (int r = 0; r < lidar.channels(); ++r)
      if (d[r] > 0) pts.push_back(dirs[r] * d[r]);
  }
  return pts;
}

// The sensor pose over the ground point p, heading along `forward`, pitched with the ground's slope.
Eigen::Isometry3d sensor_pose(const Eigen::Vector3d& p, const Eigen::Vector3d& forward) {
  const Eigen::Vector3d x = forward.normalized();
  const Eigen::Vector3d y = Eigen::Vector3d::UnitZ().cross(x).normalized();
  const Eigen::Vector3d z = x.cross(y);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = p + kSensorHeightM * z;
  return T;
}

TEST(GarageRamps, ScannedRampJoinsItsFloors) {
  const sim::World world = sim::make_world("garage", 1, 1.0);
  ASSERT_GE(world.ramps.size(), 2u);
  const sim::RayCaster rc(world.mesh);
  const sim::SpinningLidar lidar(sim::LidarConfig{});
  for (size_t k = 0; k < 2; ++k) {
    const sim::Ramp& ramp = world.ramps[k];
    ExploreConfig cfg;
    WorldModel model(cfg);
    // Drive: 10 m on the lower floor towards the ramp, up the ramp, 10 m on the upper floor.
    const Eigen::Vector3d b = ramp.bottom, t = ramp.top;
    const Eigen::Vector3d along = Eigen::Vector3d(t.x() - b.x(), t.y() - b.y(), 0).normalized();
    std::vector<Eigen::Vector3d> ground;
    for (double s = -10; s < 0; s += 1.0) ground.push_back(b + s * along);
    const double len = Eigen::Vector2d(t.x() - b.x(), t.y() - b.y()).norm();
    for (double s = 0; s <= len; s += 1.0) ground.push_back(b + (t - b) * (s / len));
    for (double s = 1; s <= 10; s += 1.0) ground.push_back(t + s * along);
    for (size_t i = 0; i < ground.size(); ++i) {
      const Eigen::Vector3d fwd = i + 1 < ground.size() ? ground[i + 1] - ground[i] : ground[i] - ground[i - 1];
      const Eigen::Isometry3d T = sensor_pose(ground[i], fwd);
      model.add_scan(T, scan(rc, lidar, T));
    }
    model.update();
    const NavGraph nav = build_nav_graph(model);
    const Eigen::Vector3d lower = b - 5 * along + Eigen::Vector3d(0, 0, kSensorHeightM),
                          upper = t + 5 * along + Eigen::Vector3d(0, 0, kSensorHeightM);
    const int s = nav.find_node(lower, 2.5, 0.5, 2), g = nav.find_node(upper, 2.5, 0.5, 2);
    ASSERT_GE(s, 0) << "ramp " << k;
    ASSERT_GE(g, 0) << "ramp " << k;
    EXPECT_NEAR(nav.graph.pos[s].z(), b.z(), 0.2);
    EXPECT_NEAR(nav.graph.pos[g].z(), t.z(), 0.2);
    float length = 0;
    const std::vector<int> path = astar(nav.graph, s, g, &length);
    if (path.empty()) {
      // Where the climb stops: the highest node reachable from the lower floor along the ramp.
      DijkstraSearch d;
      d.run_all(nav.graph, s);
      float top = -1e9f;
      Eigen::Vector3f where = Eigen::Vector3f::Zero();
      for (int v : d.reached())
        if (nav.graph.pos[v].z() > top) top = nav.graph.pos[v].z(), where = nav.graph.pos[v];
      std::printf("ramp %zu: climb stops at (%.1f, %.1f, %.2f)\n", k, where.x(), where.y(), where.z());
      for (double s2 = -2; s2 <= len + 2; s2 += 0.5) {
        const Eigen::Vector3d p = b + (t - b) * std::clamp(s2 / len, 0.0, 1.0) + along * std::min(0.0, s2);
        int ix = 0, iy = 0;
        grid_index(p.x(), cfg.column_size_m, &ix);
        grid_index(p.y(), cfg.column_size_m, &iy);
        const WorldModel::Column* c = model.column(ix, iy);
        std::printf("  s=%5.1f ramp z=%.2f column:", s2, p.z());
        if (c) {
          for (const auto& bin : c->bins) std::printf(" [%.2f %.2f]", bin.z_min, bin.z_max);
          std::printf(" ground:");
          for (const auto& gl : c->ground) std::printf(" %.2f%s", gl.z, gl.near_obstacle ? "o" : "");
        }
        std::printf("\n");
      }
    }
    EXPECT_FALSE(path.empty()) << "ramp " << k;
    EXPECT_GT(length, 0.9 * len);
  }
}

}  // namespace
}  // namespace muitare::explore
