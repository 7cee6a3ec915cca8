#include "synthetic_world.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <limits>

#include "server/explore/world/voxel_key.hpp"

namespace muitare::explore::test {

namespace {
Eigen::Matrix3d rotation(const Box& b) {
  return (Eigen::AngleAxisd(b.yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(b.pitch, Eigen::Vector3d::UnitY()))
      .toRotationMatrix();
}

Box wall(double x0, double y0, double x1, double y1, double height, double thick = 0.2, double z0 = 0) {
  Box b;
  b.center = Eigen::Vector3d((x0 + x1) / 2, (y0 + y1) / 2, z0 + height / 2);
  b.half = Eigen::Vector3d(std::max(std::abs(x1 - x0) / 2, thick / 2), std::max(std::abs(y1 - y0) / 2, thick / 2),
                           height / 2);
  return b;
}

Box slab(double x0, double y0, double x1, double y1, double z_top, double thick = 0.3) {
  Box b = wall(x0, y0, x1, y1, thick, 0, z_top - thick);
  b.sample_faces = false;
  return b;
}
}  // namespace

double SyntheticWorld::raycast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_range) const {
  double best = std::numeric_limits<double>::infinity();
  for (const Box& b : boxes) {
    const Eigen::Matrix3d R = rotation(b);
    const Eigen::Vector3d lo = R.transpose() * (o - b.center), ld = R.transpose() * d;
    double t0 = 0, t1 = std::min(max_range, best);
    bool hit = true;
    for (int a = 0; a < 3 && hit; ++a) {
      if (std::abs(ld[a]) < 1e-12) {
        if (std::abs(lo[a]) > b.half[a]) hit = false;
        continue;
      }
      double ta = (-b.half[a] - lo[a]) / ld[a], tb = (b.half[a] - lo[a]) / ld[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      if (t0 > t1) hit = false;
    }
    if (hit && t0 > 1e-9) best = t0;
  }
  return best;
}

uint64_t SyntheticWorld::sample_key(const Eigen::Vector3d& p) {
  return pack_key({static_cast<int>(std::floor(p.x() / 0.5)), static_cast<int>(std::floor(p.y() / 0.5)),
                   static_cast<int>(std::floor(p.z() / 0.5))});
}

std::vector<Eigen::Vector3f> SyntheticWorld::scan(const Eigen::Isometry3d& T_W_S, const Lidar& lidar,
                                                  double coverage_range, std::unordered_set<uint64_t>* observed) const {
  std::vector<Eigen::Vector3f> pts;
  const Eigen::Vector3d o = T_W_S.translation();
  const Eigen::Matrix3d R = T_W_S.linear();
  for (int c = 0; c < lidar.channels; ++c) {
    const double el = (-lidar.fov_half_deg + 2 * lidar.fov_half_deg * c / std::max(1, lidar.channels - 1)) * M_PI / 180;
    for (double az = 0; az < 360; az += lidar.azimuth_step_deg) {
      const double a = az * M_PI / 180;
      const Eigen::Vector3d dS(std::cos(el) * std::cos(a), std::cos(el) * std::sin(a), std::sin(el));
      const Eigen::Vector3d dW = R * dS;
      const double t = raycast(o, dW, lidar.range_m);
      if (!std::isfinite(t)) continue;
      pts.push_back((dS * t).cast<float>());
      if (observed && t <= coverage_range) observed->insert(sample_key(o + dW * (t - 0.05)));
    }
  }
  return pts;
}

std::vector<uint64_t> SyntheticWorld::surface_samples(double spacing, double z_lo, double z_hi) const {
  std::vector<uint64_t> keys;
  for (const Box& b : boxes) {
    if (!b.sample_faces) continue;
    const Eigen::Matrix3d R = rotation(b);
    for (int axis = 0; axis < 2; ++axis) {
      for (int sign = -1; sign <= 1; sign += 2) {
        const int other = 1 - axis;
        for (double u = -b.half[other]; u <= b.half[other]; u += spacing) {
          for (double z = z_lo; z <= std::min(z_hi, 2 * b.half.z()); z += spacing) {
            Eigen::Vector3d l = Eigen::Vector3d::Zero();
            l[axis] = sign * (b.half[axis] + 0.05);
            l[other] = u;
            l.z() = -b.half.z() + z;
            const Eigen::Vector3d p = b.center + R * l;
            if (!interior.contains(p.head<2>())) continue;
            bool inside_other = false;
            for (const Box& o : boxes) {
              const Eigen::Vector3d q = rotation(o).transpose() * (p - o.center);
              if ((q.array().abs() <= o.half.array() + 0.01).all()) inside_other = true;
            }
            if (!inside_other) keys.push_back(sample_key(p));
          }
        }
      }
    }
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

SyntheticWorld SyntheticWorld::rooms(double width, double depth, int rooms_x, int rooms_y) {
  SyntheticWorld w;
  const double h = 3.0;
  w.boxes.push_back(slab(-1, -1, width + 1, depth + 1, 0.0));
  w.boxes.push_back(wall(0, 0, width, 0, h));
  w.boxes.push_back(wall(0, depth, width, depth, h));
  w.boxes.push_back(wall(0, 0, 0, depth, h));
  w.boxes.push_back(wall(width, 0, width, depth, h));
  // Interior walls on a rooms_x x rooms_y grid, each with a 2.5 m door in the middle of every wall segment.
  const double door = 2.5;
  for (int i = 1; i < rooms_x; ++i) {
    const double x = width * i / rooms_x;
    for (int j = 0; j < rooms_y; ++j) {
      const double y0 = depth * j / rooms_y, y1 = depth * (j + 1) / rooms_y, ym = (y0 + y1) / 2;
      w.boxes.push_back(wall(x, y0, x, ym - door / 2, h));
      w.boxes.push_back(wall(x, ym + door / 2, x, y1, h));
    }
  }
  for (int j = 1; j < rooms_y; ++j) {
    const double y = depth * j / rooms_y;
    for (int i = 0; i < rooms_x; ++i) {
      const double x0 = width * i / rooms_x, x1 = width * (i + 1) / rooms_x, xm = (x0 + x1) / 2;
      w.boxes.push_back(wall(x0, y, xm - door / 2, y, h));
      w.boxes.push_back(wall(xm + door / 2, y, x1, y, h));
    }
  }
  // A pillar in every room.
  for (int i = 0; i < rooms_x; ++i)
    for (int j = 0; j < rooms_y; ++j) {
      const double cx = width * (i + 0.3) / rooms_x, cy = depth * (j + 0.35) / rooms_y;
      w.boxes.push_back(wall(cx - 0.3, cy, cx + 0.3, cy, h, 0.6));
    }
  w.interior = Eigen::AlignedBox2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(width, depth));
  return w;
}

SyntheticWorld SyntheticWorld::deck(double width, double depth, int rooms_x, int rooms_y, double pillar_step) {
  SyntheticWorld w = rooms(width, depth, rooms_x, rooms_y);
  for (double x = pillar_step; x < width - 1; x += pillar_step)
    for (double y = pillar_step; y < depth - 1; y += pillar_step) {
      bool near_wall = false;
      for (int i = 1; i < rooms_x; ++i) near_wall = near_wall || std::abs(x - width * i / rooms_x) < 1.5;
      for (int j = 1; j < rooms_y; ++j) near_wall = near_wall || std::abs(y - depth * j / rooms_y) < 1.5;
      if (!near_wall) w.boxes.push_back(wall(x - 0.3, y, x + 0.3, y, 3.0, 0.6));
    }
  return w;
}

SyntheticWorld SyntheticWorld::two_floors() {
  SyntheticWorld w;
  const double W = 30, D = 20, H = 3.5;  // floor 2 deck top at z = 3.5
  w.boxes.push_back(slab(-1, -1, W + 1, D + 1, 0.0));
  // Upper deck over x in [0, 30], y in [8, 20], with the ramp along y in [0, 4] rising over x in [4, 24].
  w.boxes.push_back(slab(0, 8, W, D, H));
  const double ramp_len = 20.0, ramp_angle = std::atan2(H, ramp_len);
  Box ramp;
  ramp.half = Eigen::Vector3d(std::hypot(ramp_len, H) / 2, 2.0, 0.15);
  ramp.center = Eigen::Vector3d(4 + ramp_len / 2, 2.0, H / 2 - 0.15 * std::cos(ramp_angle));
  ramp.pitch = -ramp_angle;
  ramp.sample_faces = false;
  w.boxes.push_back(ramp);
  // A landing joining the ramp's top to the deck.
  w.boxes.push_back(slab(24, 0, W, 8, H));
  // Outer walls (two floors tall) and a few pillars on both levels.
  w.boxes.push_back(wall(0, 0, W, 0, 2 * H));
  w.boxes.push_back(wall(0, D, W, D, 2 * H));
  w.boxes.push_back(wall(0, 0, 0, D, 2 * H));
  w.boxes.push_back(wall(W, 0, W, D, 2 * H));
  for (double x : {8.0, 16.0}) {
    w.boxes.push_back(wall(x - 0.3, 12, x + 0.3, 12, H - 0.3, 0.6));
    w.boxes.push_back(wall(x - 0.3, 15, x + 0.3, 15, 2.5, 0.6, H));
  }
  w.interior = Eigen::AlignedBox2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(W, D));
  return w;
}

namespace {
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}
}  // namespace

RunResult run_exploration(const SyntheticWorld& world, const RunOptions& opt) {
  RunResult rr;
  SubmapPlanner planner(opt.config);
  const std::vector<uint64_t> samples = world.surface_samples(0.5, 0.25, 2.75);
  std::unordered_set<uint64_t> observed;
  const int K = static_cast<int>(opt.starts.size());
  std::vector<AgentId> ids;
  std::vector<Eigen::Vector3d> pos = opt.starts;
  std::vector<std::vector<Eigen::Vector3d>> paths(K);
  std::vector<size_t> next_wp(K, 0);
  rr.distance_m.assign(K, 0);
  for (int k = 0; k < K; ++k) ids.push_back(static_cast<AgentId>(k + 1));
  const double h = opt.config.sensor_height_m;
  auto coverage = [&] {
    size_t n = 0;
    for (uint64_t s : samples) n += observed.count(s);
    return samples.empty() ? 0.0 : static_cast<double>(n) / samples.size();
  };
  auto do_scan = [&](int k) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = pos[k] + Eigen::Vector3d(0, 0, h);
    const auto pts = world.scan(T, opt.lidar, opt.config.coverage_range_m, &observed);
    planner.add_scan(ids[k], T, pts);
    if (opt.record) opt.record->emplace_back(T, pts);
  };
  for (int k = 0; k < K; ++k) do_scan(k);
  double next_plan = 0;
  std::vector<double> since_scan(K, 0);
  for (double t = 0; t <= opt.max_time_s; t += opt.dt_s) {
    rr.time_s = t;
    if (t + 1e-9 >= next_plan) {
      next_plan += opt.plan_period_s;
      for (int k = 0; k < K; ++k) planner.set_agent_position(ids[k], pos[k] + Eigen::Vector3d(0, 0, h));
      const auto wall0 = std::chrono::steady_clock::now();
      const double cpu0 = thread_cpu_ms();
      const PlanResult r = planner.plan(t, ids, opt.mode);
      rr.plan_cpu_ms.push_back(thread_cpu_ms() - cpu0);
      rr.plan_wall_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0).count());
      ++rr.plans;
      if (std::getenv("EXPLORE_VERBOSE")) {
        std::printf("t %.1f cells u/e/x/unr %d/%d/%d/%d complete %d world %.1f global %.1f local %.1f ms %s\n", t,
                    r.cells_unexplored, r.cells_exploring, r.cells_explored, r.cells_unreachable,
                    r.exploration_complete, r.world_ms, r.global_ms, r.local_ms, r.message.c_str());
        for (const AgentPlan& ap : r.agents)
          std::printf("  agent %d %s vp %d cells %d path %zu (local %zu) at %.1f %.1f %.1f\n", ap.agent,
                      to_string(ap.status), ap.viewpoints, ap.assigned_cells, ap.path_M.size(), ap.local_waypoints,
                      pos[ap.agent - 1].x(), pos[ap.agent - 1].y(), pos[ap.agent - 1].z());
        if (std::getenv("EXPLORE_VERBOSE_PATH"))
          for (size_t q = 0; q < r.agents[0].path_M.size() && q < 12; ++q)
            std::printf("    wp %.2f %.2f %.2f\n", r.agents[0].path_M[q].x(), r.agents[0].path_M[q].y(), r.agents[0].path_M[q].z());
      }
      rr.global_ms.push_back(r.global_ms);
      rr.world_ms.push_back(r.world_ms);
      for (const AgentPlan& ap : r.agents) rr.local_ms.push_back(ap.local_ms);
      for (int k = 0; k < K; ++k) {
        paths[k] = r.agents[k].path_M;
        next_wp[k] = 0;
      }
      if (r.exploration_complete) {
        rr.complete = true;
        if (opt.stop_when_complete) break;
      }
    }
    for (int k = 0; k < K; ++k) {
      double budget = opt.speed_mps * opt.dt_s;
      const double before = budget;
      while (budget > 1e-9 && next_wp[k] < paths[k].size()) {
        const Eigen::Vector3d target = paths[k][next_wp[k]];
        const Eigen::Vector3d d = target - pos[k];
        const double len = d.norm();
        Eigen::Vector3d np = len <= budget ? target : Eigen::Vector3d(pos[k] + d * (budget / len));
        const Eigen::Vector3d seg = np - pos[k];
        if (seg.norm() > 1e-6) {
          const Eigen::Vector3d o = pos[k] + Eigen::Vector3d(0, 0, 0.5);
          if (world.raycast(o, seg.normalized(), seg.norm()) < seg.norm()) ++rr.wall_crossings;
        }
        const bool reached = len <= budget;
        budget -= std::min(len, budget);
        pos[k] = np;
        rr.max_z = std::max(rr.max_z, np.z());
        if (reached) ++next_wp[k];
      }
      rr.distance_m[k] += before - budget;
      since_scan[k] += before - budget;
      if (since_scan[k] >= 1.0 || (t - std::floor(t) < 1e-9)) {
        since_scan[k] = 0;
        do_scan(k);
      }
    }
    const double cov = coverage();
    if (rr.time_to_90_s < 0 && cov >= 0.9) rr.time_to_90_s = t;
  }
  rr.coverage = coverage();
  rr.final_positions = pos;
  return rr;
}

}  // namespace muitare::explore::test
