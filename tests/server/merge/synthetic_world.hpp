// Test support: a synthetic structured world of axis-aligned boxes on a ground plane, a 16-channel lidar
// ray-cast against it, and scripted agents that emit keyframes. Ground truth (frame W) lives only here.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "server/mapping/keyframe.hpp"

namespace muitare::test {

struct Box {
  Eigen::Vector3d lo, hi;
};

struct World {
  std::vector<Box> boxes;
  void add(double x0, double y0, double x1, double y1, double h) {
    boxes.push_back({{std::min(x0, x1), std::min(y0, y1), 0.0}, {std::max(x0, x1), std::max(y0, y1), h}});
  }
  // Walls of a rectangle [x0,x1] x [y0,y1] (0.2 m thick, 3 m high) with optional doorways (gaps) given as
  // (side, centre, width): side 0 = south (y0), 1 = east (x1), 2 = north (y1), 3 = west (x0).
  struct Door {
    int side;
    double centre, width;
  };
  void add_room(double x0, double y0, double x1, double y1, const std::vector<Door>& doors = {}) {
    const double t = 0.2, h = 3.0;
    auto wall = [&](int side, double a0, double a1) {
      std::vector<std::pair<double, double>> spans = {{a0, a1}};
      for (const auto& d : doors) {
        if (d.side != side) continue;
        std::vector<std::pair<double, double>> next;
        for (auto [s0, s1] : spans) {
          const double g0 = d.centre - d.width / 2, g1 = d.centre + d.width / 2;
          if (g1 <= s0 || g0 >= s1) {
            next.push_back({s0, s1});
            continue;
          }
          if (g0 > s0) next.push_back({s0, g0});
          if (g1 < s1) next.push_back({g1, s1});
        }
        spans = next;
      }
      for (auto [s0, s1] : spans) {
        if (side == 0) add(s0, y0 - t, s1, y0, h);
        if (side == 2) add(s0, y1, s1, y1 + t, h);
        if (side == 1) add(x1, s0, x1 + t, s1, h);
        if (side == 3) add(x0 - t, s0, x0, s1, h);
      }
    };
    wall(0, x0 - t, x1 + t);
    wall(2, x0 - t, x1 + t);
    wall(1, y0, y1);
    wall(3, y0, y1);
  }
  // Random clutter (cars, crates, pillars) in a region, seeded; keeps the given rectangles free (lanes
  // the agents drive along), each as (x0, y0, x1, y1).
  void add_clutter(double x0, double y0, double x1, double y1, int count, uint32_t seed,
                   const std::vector<Eigen::Vector4d>& keep_free, Eigen::Vector2d offset = Eigen::Vector2d::Zero()) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> ux(x0, x1), uy(y0, y1), us(0.4, 2.5), uh(0.5, 2.8);
    int placed = 0;
    for (int tries = 0; placed < count && tries < 50 * count; ++tries) {
      const double cx = ux(rng), cy = uy(rng), sx = us(rng), sy = us(rng), h = uh(rng);
      bool blocked = false;
      for (const auto& r : keep_free) {
        if (cx + sx / 2 > r[0] && cx - sx / 2 < r[2] && cy + sy / 2 > r[1] && cy - sy / 2 < r[3]) blocked = true;
      }
      if (blocked) continue;
      add(cx - sx / 2 + offset.x(), cy - sy / 2 + offset.y(), cx + sx / 2 + offset.x(), cy + sy / 2 + offset.y(), h);
      ++placed;
    }
  }
  void add_clutter(double x0, double y0, double x1, double y1, int count, uint32_t seed, double lane_y,
                   double lane_half_width = 1.5) {
    add_clutter(x0, y0, x1, y1, count, seed, {Eigen::Vector4d(x0 - 1, lane_y - lane_half_width, x1 + 1, lane_y + lane_half_width)});
  }
};

struct Lidar {
  int channels = 16;
  double min_elevation_deg = -15, max_elevation_deg = 15;
  int azimuth_steps = 900;  // 0.4 degree
  double max_range_m = 30.0;
  double noise_m = 0.01;
  double voxel_m = 0.2;  // the agent's downsampling before sending
};

// Ray-cast scan in the sensor frame S for the sensor pose T_W_S.
inline std::vector<Eigen::Vector3f> scan(const World& world, const Eigen::Isometry3d& T_W_S, const Lidar& lidar,
                                         std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, lidar.noise_m);
  const Eigen::Vector3d o = T_W_S.translation();
  const Eigen::Matrix3d R = T_W_S.linear();
  std::vector<Eigen::Vector3f> out;
  // Voxel keys of emitted points (the firmware's downsampling).
  std::vector<int64_t> keys;
  for (int c = 0; c < lidar.channels; ++c) {
    const double el = (lidar.min_elevation_deg +
                       (lidar.max_elevation_deg - lidar.min_elevation_deg) * c / std::max(1, lidar.channels - 1)) *
                      std::numbers::pi / 180.0;
    for (int a = 0; a < lidar.azimuth_steps; ++a) {
      const double az = 2.0 * std::numbers::pi * a / lidar.azimuth_steps;
      const Eigen::Vector3d d_S(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const Eigen::Vector3d d = R * d_S;
      double best = lidar.max_range_m;
      if (d.z() < -1e-9) best = std::min(best, -o.z() / d.z());  // ground z = 0
      for (const auto& b : world.boxes) {
        double t0 = 0, t1 = best;
        bool hit = true;
        for (int k = 0; k < 3 && hit; ++k) {
          if (std::abs(d[k]) < 1e-12) {
            if (o[k] < b.lo[k] || o[k] > b.hi[k]) hit = false;
            continue;
          }
          double ta = (b.lo[k] - o[k]) / d[k], tb = (b.hi[k] - o[k]) / d[k];
          if (ta > tb) std::swap(ta, tb);
          t0 = std::max(t0, ta);
          t1 = std::min(t1, tb);
          if (t0 > t1) hit = false;
        }
        if (hit && t0 > 0.05 && t0 < best) best = t0;
      }
      if (best >= lidar.max_range_m) continue;
      const Eigen::Vector3d p = d_S * (best + noise(rng));
      const int64_t kx = static_cast<int64_t>(std::floor(p.x() / lidar.voxel_m)) + (1 << 20);
      const int64_t ky = static_cast<int64_t>(std::floor(p.y() / lidar.voxel_m)) + (1 << 20);
      const int64_t kz = static_cast<int64_t>(std::floor(p.z() / lidar.voxel_m)) + (1 << 20);
      keys.push_back((kx << 42) | (ky << 21) | kz);
      out.push_back(p.cast<float>());
    }
  }
  // Keep one point per voxel (the first), like a downsampling agent.
  std::vector<size_t> order(out.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t x, size_t y) { return keys[x] < keys[y]; });
  std::vector<Eigen::Vector3f> down;
  for (size_t i = 0; i < order.size(); ++i) {
    if (i == 0 || keys[order[i]] != keys[order[i - 1]]) down.push_back(out[order[i]]);
  }
  return down;
}

inline Eigen::Isometry3d planar(double x, double y, double yaw, double z = 0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

// An agent driving through the world at constant speed, along a scripted route or along waypoints the
// merge engine asked for. It emits a keyframe every keyframe_spacing_m.
struct ScriptedAgent {
  server::AgentId id = 1;
  uint32_t session = 0;
  Eigen::Isometry3d T_W_A = Eigen::Isometry3d::Identity();  // ground truth start pose (odometry origin)
  std::vector<Eigen::Vector2d> route_W;                       // exploration script, world frame
  size_t route_next = 0;
  Eigen::Vector2d pos_W = Eigen::Vector2d::Zero();
  double yaw_W = 0;
  double speed = 1.0;
  double sensor_height = 0.5;
  double keyframe_spacing_m = 2.0;
  double since_keyframe = 1e9;
  uint32_t next_id = 0;

  Eigen::Isometry3d T_W_B() const { return planar(pos_W.x(), pos_W.y(), yaw_W); }
  Eigen::Isometry3d T_A_B() const { return T_W_A.inverse() * T_W_B(); }

  // Moves for dt toward the given target (world frame); returns distance moved.
  double drive_to(const Eigen::Vector2d& target, double dt) {
    const Eigen::Vector2d d = target - pos_W;
    const double n = d.norm();
    if (n < 1e-6) return 0;
    const double step = std::min(n, speed * dt);
    yaw_W = std::atan2(d.y(), d.x());
    pos_W += d / n * step;
    since_keyframe += step;
    return step;
  }

  // One step: follow `waypoints_W` if not empty (engine request), else the route.
  void step(double dt, std::vector<Eigen::Vector2d>* waypoints_W) {
    double left = dt;
    for (int guard = 0; guard < 8 && left > 1e-9; ++guard) {
      Eigen::Vector2d target;
      if (waypoints_W != nullptr && !waypoints_W->empty()) {
        target = waypoints_W->front();
      } else if (route_next < route_W.size()) {
        target = route_W[route_next];
      } else {
        return;
      }
      const double moved = drive_to(target, left);
      left -= moved / speed;
      if ((target - pos_W).norm() < 1e-3) {
        if (waypoints_W != nullptr && !waypoints_W->empty()) {
          waypoints_W->erase(waypoints_W->begin());
        } else {
          ++route_next;
        }
      }
      if (moved < 1e-9) break;
    }
  }

  bool keyframe_due() const { return since_keyframe >= keyframe_spacing_m; }

  server::Keyframe make_keyframe(const World& world, const Lidar& lidar, double stamp, std::mt19937& rng) {
    since_keyframe = 0;
    server::Keyframe kf;
    kf.agent = id;
    kf.id = next_id++;
    kf.session = session;
    kf.stamp_s = stamp;
    const Eigen::Isometry3d T_B_S = planar(0, 0, 0, sensor_height);
    kf.T_A_S = T_A_B() * T_B_S;
    kf.points_S = scan(world, T_W_B() * T_B_S, lidar, rng);
    return kf;
  }
};

}  // namespace muitare::test
