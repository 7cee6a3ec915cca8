#include "sim/scenario_config.hpp"

#include <cmath>
#include <string>

namespace muitare::sim {
namespace {

[[noreturn]] void fail(const std::string& field, const std::string& why) {
  throw ScenarioError("scenario field '" + field + "': " + why);
}

void require_finite(double v, const char* field) {
  if (!std::isfinite(v)) fail(field, "must be a finite number");
}

void require_range(double v, double lo, double hi, const char* field) {
  require_finite(v, field);
  if (v < lo || v > hi) fail(field, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + std::to_string(v));
}

}  // namespace

const char* to_string(StartPlacement placement) {
  switch (placement) {
    case StartPlacement::kRandom: return "random";
    case StartPlacement::kFar: return "far";
    case StartPlacement::kNear: return "near";
  }
  return "random";
}

StartPlacement parse_start_placement(const std::string& text, const char* field) {
  if (text == "random") return StartPlacement::kRandom;
  if (text == "far") return StartPlacement::kFar;
  if (text == "near") return StartPlacement::kNear;
  fail(field, "unknown start placement '" + text + "' (random, far, near)");
}

void validate(const ScenarioConfig& c) {
  const std::string& w = c.world;
  const bool known = w == "rooms" || w == "loop" || w == "campus-patch" || w == "campus" || w == "garage" ||
                     (w.rfind("mesh:", 0) == 0 && w.size() > 5);
  if (!known) fail("world", "unknown world '" + w + "' (rooms, loop, campus-patch, campus, garage, mesh:<file>)");
  require_range(c.size_scale, 0.05, 4.0, "size_scale");
  if (w == "garage" && c.size_scale < 0.35) fail("size_scale", "the garage needs size_scale >= 0.35 (its ramps are 18 m long)");
  if (c.robots < 1 || c.robots > 64) fail("robots", "must be 1..64, got " + std::to_string(c.robots));
  require_range(c.near_radius_m, 1.0, 1000.0, "near_radius_m");
  require_range(c.min_start_separation_m, 1.2, 1000.0, "min_start_separation_m");
  require_range(c.physics_dt_s, 0.001, 0.02, "physics_dt_s");
  if (std::abs(std::round(c.physics_dt_s * 1e6) - c.physics_dt_s * 1e6) > 1e-6)
    fail("physics_dt_s", "must be a whole number of microseconds");

  const LidarConfig& l = c.lidar;
  if (l.channels < 1 || l.channels > 128) fail("lidar.channels", "must be 1..128, got " + std::to_string(l.channels));
  require_range(l.min_elevation_deg, -89.0, 89.0, "lidar.min_elevation_deg");
  require_range(l.max_elevation_deg, -89.0, 89.0, "lidar.max_elevation_deg");
  if (l.max_elevation_deg < l.min_elevation_deg) fail("lidar.max_elevation_deg", "must be >= lidar.min_elevation_deg");
  if (l.channels > 1 && l.max_elevation_deg == l.min_elevation_deg)
    fail("lidar.max_elevation_deg", "must differ from lidar.min_elevation_deg when channels > 1");
  require_range(l.horizontal_resolution_deg, 0.05, 45.0, "lidar.horizontal_resolution_deg");
  const double columns = 360.0 / l.horizontal_resolution_deg;
  if (std::abs(columns - std::round(columns)) > 1e-6)
    fail("lidar.horizontal_resolution_deg", "must divide 360 into a whole number of columns");
  require_range(l.rotation_hz, 1.0, 50.0, "lidar.rotation_hz");
  require_range(l.max_range_m, 1.0, 300.0, "lidar.max_range_m");
  require_range(l.min_range_m, 0.0, l.max_range_m, "lidar.min_range_m");
  require_range(l.range_noise_stddev_m, 0.0, 1.0, "lidar.range_noise_stddev_m");
  // A step must not sweep more than one revolution (chunks never span two revolutions).
  if (l.rotation_hz * c.physics_dt_s > 1.0) fail("lidar.rotation_hz", "one physics step must sweep at most one revolution");

  const OdometryDriftConfig& o = c.odometry;
  require_range(o.translation_stddev_per_sqrt_m, 0.0, 1.0, "odometry.translation_stddev_per_sqrt_m");
  require_range(o.yaw_stddev_deg_per_sqrt_m, 0.0, 10.0, "odometry.yaw_stddev_deg_per_sqrt_m");
  require_range(o.scale_error_stddev, 0.0, 0.2, "odometry.scale_error_stddev");

  const VehicleConfig& v = c.vehicle;
  require_range(v.max_speed_mps, 0.1, 3.0, "vehicle.max_speed_mps");
  require_range(v.max_accel_mps2, 0.1, 5.0, "vehicle.max_accel_mps2");
  require_range(v.max_yaw_rate_rps, 0.1, 4.0, "vehicle.max_yaw_rate_rps");
  require_range(v.max_yaw_accel_rps2, 0.1, 20.0, "vehicle.max_yaw_accel_rps2");

  require_range(c.coverage.voxel_m, 0.1, 10.0, "coverage.voxel_m");
  require_range(c.coverage.coverage_range_m, 0.5, 300.0, "coverage.coverage_range_m");
  if (c.coverage.column_stride < 1 || c.coverage.column_stride > 64) fail("coverage.column_stride", "must be 1..64");
  for (int k = 0; k < 4; ++k) require_finite(c.mesh_start_region[k], "mesh_start_region");
  if (!c.explicit_starts.empty() && static_cast<int>(c.explicit_starts.size()) != c.robots)
    fail("explicit_starts", "needs one pose per robot (" + std::to_string(c.robots) + "), got " + std::to_string(c.explicit_starts.size()));
  for (const auto& p : c.explicit_starts)
    for (double v : p) require_finite(v, "explicit_starts");
}

}  // namespace muitare::sim
