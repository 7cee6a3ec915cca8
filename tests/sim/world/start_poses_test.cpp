// Start placement leaves room to turn on the spot: every drawn start is at least the turning disc's radius
// from any wall, measured exactly against the world's triangles (horizontal distance within the body's
// height band), in a constructed world of thin walls the free-space cells do not see and in the generated
// worlds over seeds.
#include "sim/lidar/ray_caster.hpp"
#include "sim/scenario_config.hpp"
#include "sim/world/free_space.hpp"
#include "sim/world/start_poses.hpp"
#include "sim/world/world_factory.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace muitare::sim {
namespace {

using Vec2 = Eigen::Vector2d;

double point_segment_distance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

// Reference: the horizontal distance from the vertical line through p to the part of triangle (a, b, c)
// between heights z_lo and z_hi (clip by both planes, project, 2D point-to-convex-polygon distance).
double horizontal_distance(const Vec2& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                           const Eigen::Vector3d& c, double z_lo, double z_hi) {
  std::vector<Eigen::Vector3d> poly{a, b, c};
  auto clip = [&](double z, bool keep_above) {
    std::vector<Eigen::Vector3d> out;
    for (size_t i = 0; i < poly.size(); ++i) {
      const Eigen::Vector3d& u = poly[i];
      const Eigen::Vector3d& v = poly[(i + 1) % poly.size()];
      const bool in_u = keep_above ? u.z() >= z : u.z() <= z;
      const bool in_v = keep_above ? v.z() >= z : v.z() <= z;
      if (in_u) out.push_back(u);
      if (in_u != in_v) out.push_back(u + (v - u) * ((z - u.z()) / (v.z() - u.z())));
    }
    poly = out;
  };
  clip(z_lo, true);
  if (!poly.empty()) clip(z_hi, false);
  if (poly.empty()) return 1e300;
  double d = 1e300;
  bool inside = poly.size() >= 3;
  double sign = 0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Vec2 u = poly[i].head<2>(), v = poly[(i + 1) % poly.size()].head<2>();
    d = std::min(d, point_segment_distance(p, u, v));
    const Vec2 e = v - u, w = p - u;
    const double cross = e.x() * w.y() - e.y() * w.x();
    if (std::abs(cross) < 1e-12) continue;
    if (sign == 0) sign = cross;
    if (cross * sign < 0) inside = false;
  }
  return inside && sign != 0 ? 0.0 : d;
}

// The nearest wall-like triangle (not ground: normal within 25 degrees of vertical) to a start's body.
double nearest_wall(const World& w, const Eigen::Vector3d& ground, const TurnClearance& c) {
  double d = 1e300;
  for (const auto& t : w.mesh.triangles) {
    const Eigen::Vector3d a = w.mesh.vertices[t[0]].cast<double>(), b = w.mesh.vertices[t[1]].cast<double>(),
                          cc = w.mesh.vertices[t[2]].cast<double>();
    const Eigen::Vector3d n = (b - a).cross(cc - a);
    if (n.norm() <= 0 || std::abs(n.normalized().z()) >= c.ground_normal_z) continue;
    d = std::min(d, horizontal_distance(ground.head<2>(), a, b, cc, ground.z() + c.low_m, ground.z() + c.high_m));
  }
  return d;
}

// A 24 x 24 m floor crossed by thin (8 cm) wall segments every 2 m that stand between the free-space cells'
// centres (cells of 0.5 m from x = 0: centres at .25 and .75; walls at [x + 0.35, x + 0.43]): the downward
// probes never hit them, so the cells say "drivable all round" right beside a wall.
World thin_wall_world() {
  World w;
  w.name = "thin-walls";
  w.mesh.add_box_minmax({-1, -1, -0.5}, {25, 25, 0.0});
  for (int i = 1; i < 12; ++i) {
    const double x = 2.0 * i + 0.35;
    for (double y0 : {1.0, 7.0, 13.0, 19.0}) w.mesh.add_box_minmax({x, y0, 0.0}, {x + 0.08, y0 + 4.0, 1.2});
  }
  w.bounds.min = {0, 0, -0.5};
  w.bounds.max = {24, 24, 2.5};
  w.floor_levels = {0.0};
  w.ground_hint = Eigen::Vector3d(1.25, 1.25, 0.0);
  return w;
}

TEST(StartPoses, HasRoomToTurnMatchesTheExactDistanceToAWall) {
  World w;
  w.mesh.add_box_minmax({-5, -5, -0.5}, {5, 5, 0.0});
  w.mesh.add_box_minmax({1.0, -5, 0.0}, {1.1, 5, 1.0});  // a wall 1 m east of the origin
  w.mesh.add_ramp(-4, -1, -1, 1, 0.0, 0.0, 0.8, 0);      // ground rising (15 degrees) is no wall
  const RayCaster rc(w.mesh);
  const TurnClearance c = turn_clearance_for_default_vehicle();
  EXPECT_NEAR(c.radius_m, 0.6, 0.01);  // 0.54 m half-diagonal of the 0.9 x 0.6 m body + 6 cm
  EXPECT_TRUE(has_room_to_turn(rc, {0.3, 3.0, 0.0}, c));
  EXPECT_TRUE(has_room_to_turn(rc, {1.0 - c.radius_m - 0.02, 3.0, 0.0}, c));
  EXPECT_FALSE(has_room_to_turn(rc, {1.0 - c.radius_m + 0.02, 3.0, 0.0}, c));
  EXPECT_FALSE(has_room_to_turn(rc, {1.16, 3.0, 0.0}, c));  // just beyond it on the other side
  // Beside the ramp's foot the rising surface does not count, its vertical side does.
  EXPECT_TRUE(has_room_to_turn(rc, {-4.2, 0.0, 0.0}, c));
  EXPECT_FALSE(has_room_to_turn(rc, {-2.5, 1.3, 0.0}, c));
}

TEST(StartPoses, ThinWallsBetweenCellCentresDoNotGetAStartBesideThem) {
  const World w = thin_wall_world();
  const RayCaster rc(w.mesh);
  const FreeSpaceGraph fs(w, rc);
  ScenarioConfig cfg;
  cfg.robots = 6;
  const TurnClearance c = turn_clearance_for_default_vehicle();
  TurnClearance cells_only = c;  // what session 8 did: the free-space probe alone
  cells_only.radius_m = 0;
  double closest_cells_only = 1e300;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    for (const auto& s : choose_start_poses(w, fs, rc, cfg, seed, cells_only))
      closest_cells_only = std::min(closest_cells_only, nearest_wall(w, s.ground, c));
    const auto starts = choose_start_poses(w, fs, rc, cfg, seed, c);
    ASSERT_EQ(starts.size(), 6u);
    for (const auto& s : starts) EXPECT_GE(nearest_wall(w, s.ground, c), c.radius_m - 0.01) << "seed " << seed;
  }
  // The scene discriminates: without the geometry check starts land within 0.2 m of a wall.
  EXPECT_LT(closest_cells_only, 0.2);
}

TEST(StartPoses, GeneratedWorldsLeaveRoomToTurnOverSeeds) {
  const TurnClearance c = turn_clearance_for_default_vehicle();
  for (const char* name : {"rooms", "loop", "campus-patch"}) {
    for (uint64_t seed = 1; seed <= 8; ++seed) {
      const World w = make_world(name, seed, 1.0);
      const RayCaster rc(w.mesh);
      const FreeSpaceGraph fs(w, rc);
      ScenarioConfig cfg;
      cfg.world = name;
      cfg.robots = 3;
      for (StartPlacement p : {StartPlacement::kRandom, StartPlacement::kFar, StartPlacement::kNear}) {
        cfg.start_placement = p;
        for (const auto& s : choose_start_poses(w, fs, rc, cfg, seed, c))
          EXPECT_GE(nearest_wall(w, s.ground, c), c.radius_m - 0.01) << name << " seed " << seed << " " << to_string(p);
      }
    }
  }
}

TEST(StartPoses, NoRoomAnywhereIsAClearError) {
  // A corridor 1.1 m wide: drivable ground, but no disc of 0.6 m fits anywhere.
  World w;
  w.name = "narrow";
  w.mesh.add_box_minmax({-1, -1, -0.5}, {21, 4, 0.0});
  w.mesh.add_box_minmax({-1, -1, 0.0}, {21, 1.0, 1.2});
  w.mesh.add_box_minmax({-1, 2.1, 0.0}, {21, 4, 1.2});
  w.bounds.min = {0, 0, -0.5};
  w.bounds.max = {20, 3, 2.5};
  w.floor_levels = {0.0};
  w.ground_hint = Eigen::Vector3d(10, 1.55, 0.0);
  const RayCaster rc(w.mesh);
  const FreeSpaceGraph fs(w, rc);
  ScenarioConfig cfg;
  cfg.robots = 1;
  try {
    choose_start_poses(w, fs, rc, cfg, 1);
    ADD_FAILURE() << "placed a robot with no room to turn";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("robots"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace muitare::sim
