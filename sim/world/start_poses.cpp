#include "sim/world/start_poses.hpp"

#include "sim/physics/physics_world.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

namespace muitare::sim {
namespace {

// Drivable ground within 1.2 m all around (a robot turning on the spot hits nothing).
bool clear_around(const FreeSpaceGraph& fs, const Eigen::Vector3d& p) {
  for (int k = 0; k < 8; ++k) {
    const double a = k * M_PI / 4;
    for (double r : {0.6, 1.2}) {
      const int j = fs.cell_at(p + Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.3));
      if (j < 0 || std::abs(fs.cells()[j].z - p.z()) > 0.4) return false;
    }
  }
  return true;
}

}  // namespace

TurnClearance turn_clearance_for_default_vehicle() {
  const VehicleShape shape;
  TurnClearance c;
  c.radius_m = std::hypot(shape.length_m / 2, shape.width_m / 2) + 0.06;
  c.high_m = shape.base_height_m() + 0.05 + shape.body_height_m / 2;
  return c;
}

bool has_room_to_turn(const RayCaster& caster, const Eigen::Vector3d& ground, const TurnClearance& c) {
  const int heights = std::max(1, c.heights);
  for (int h = 0; h < heights; ++h) {
    const double z = heights == 1 ? c.low_m : c.low_m + (c.high_m - c.low_m) * h / (heights - 1);
    const Eigen::Vector3f origin = (ground + Eigen::Vector3d(0, 0, z)).cast<float>();
    for (int k = 0; k < c.directions; ++k) {
      const double a = 2 * M_PI * k / c.directions;
      const Eigen::Vector3f dir(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0.f);
      const RayHit hit = caster.cast(origin, dir, 0.f, static_cast<float>(c.radius_m));
      if (hit.hit && std::abs(hit.normal.z()) < c.ground_normal_z) return false;
    }
  }
  return true;
}

std::vector<StartPose> choose_start_poses(const World& world, const FreeSpaceGraph& fs, const ScenarioConfig& cfg,
                                          uint64_t seed) {
  const RayCaster caster(world.mesh);
  return choose_start_poses(world, fs, caster, cfg, seed);
}

std::vector<StartPose> choose_start_poses(const World& world, const FreeSpaceGraph& fs, const RayCaster& caster,
                                          const ScenarioConfig& cfg, uint64_t seed, const TurnClearance& clearance) {
  if (!cfg.explicit_starts.empty()) {
    std::vector<StartPose> out;
    for (size_t i = 0; i < cfg.explicit_starts.size(); ++i) {
      const auto& e = cfg.explicit_starts[i];
      const int j = fs.cell_at({e[0], e[1], e[2] + 0.3});
      if (j < 0)
        throw ScenarioError("scenario field 'explicit_starts': pose " + std::to_string(i) + " (" + std::to_string(e[0]) + ", " +
                            std::to_string(e[1]) + ", " + std::to_string(e[2]) + ") is not on drivable ground");
      out.push_back({{e[0], e[1], fs.cells()[j].z}, e[3]});
    }
    return out;
  }
  const int comp = fs.main_component();
  std::vector<Eigen::Vector3d> candidates;
  for (const auto& c : fs.cells()) {
    if (c.component != comp || comp < 0) continue;
    const Eigen::Vector3d p = fs.cell_centre(c);
    if (world.has_start_region()) {
      const auto& r = world.start_region;
      if (p.x() < r[0] || p.y() < r[1] || p.x() > r[2] || p.y() > r[3]) continue;
    }
    candidates.push_back(p);
  }
  auto clear = [&](const Eigen::Vector3d& p) { return clear_around(fs, p) && has_room_to_turn(caster, p, clearance); };
  std::mt19937_64 rng(seed);
  std::vector<StartPose> out;
  auto separated = [&](const Eigen::Vector3d& p) {
    for (const auto& s : out)
      if ((s.ground - p).norm() < cfg.min_start_separation_m) return false;
    return true;
  };
  if (candidates.empty())
    throw ScenarioError("scenario field 'robots': no drivable ground to place robots on in world '" + world.name + "'");
  std::uniform_int_distribution<size_t> pick(0, candidates.size() - 1);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI);
  for (int i = 0; i < cfg.robots; ++i) {
    bool placed = false;
    if (cfg.start_placement == StartPlacement::kFar && i > 0) {
      // Farthest-point sampling over random clear candidates.
      double best = -1;
      Eigen::Vector3d best_p;
      for (int t = 0; t < 400; ++t) {
        const Eigen::Vector3d p = candidates[pick(rng)];
        if (!separated(p) || !clear(p)) continue;
        double d = 1e300;
        for (const auto& s : out) d = std::min(d, (s.ground - p).norm());
        if (d > best) {
          best = d;
          best_p = p;
        }
      }
      if (best >= 0) {
        out.push_back({best_p, yaw(rng)});
        placed = true;
      }
    } else {
      for (int t = 0; t < 4000 && !placed; ++t) {
        const Eigen::Vector3d p = candidates[pick(rng)];
        if (cfg.start_placement == StartPlacement::kNear && i > 0 &&
            (p - out.front().ground).norm() > cfg.near_radius_m)
          continue;
        if (!separated(p) || !clear(p)) continue;
        out.push_back({p, yaw(rng)});
        placed = true;
      }
    }
    if (!placed)
      throw ScenarioError("scenario field 'robots': cannot place robot " + std::to_string(i + 1) + " of " +
                          std::to_string(cfg.robots) + " in world '" + world.name +
                          "' (not enough clear ground: room to turn on the spot and the start separation)");
  }
  return out;
}

}  // namespace muitare::sim
