// Everything a simulation run is built from: one config struct holding every default, and its
// validation. A bad value ends with ScenarioError whose message names the field (e.g. "lidar.channels").
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace muitare::sim {

// Thrown for invalid scenario values, unknown worlds, missing/degenerate meshes and unplaceable robots.
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A spinning multi-channel lidar (VLP-16-like). Channels are spread evenly from min to max elevation;
// ring 0 is the lowest. One revolution takes 1 / rotation_hz seconds; each physics step casts only the
// columns the sensor sweeps in that step.
struct LidarConfig {
  int channels = 16;
  double min_elevation_deg = -15.0;
  double max_elevation_deg = 15.0;
  double horizontal_resolution_deg = 1.0;  // 360 / this columns per revolution, must divide 360 evenly
  double rotation_hz = 10.0;
  double max_range_m = 100.0;
  double min_range_m = 0.3;                 // returns closer than this are dropped (own body)
  double range_noise_stddev_m = 0.01;       // Gaussian range noise per return
};

// Odometry drift: random walks whose variance grows with distance travelled (per metre driven).
struct OdometryDriftConfig {
  double translation_stddev_per_sqrt_m = 0.01;  // per axis (x, y in the base frame) per sqrt(metre)
  double yaw_stddev_deg_per_sqrt_m = 0.05;      // heading random walk per sqrt(metre)
  double scale_error_stddev = 0.0;              // a constant wheel-scale error drawn once per robot
};

// Vehicle limits (the firmware's follower sees these through the velocity it can reach).
struct VehicleConfig {
  double max_speed_mps = 3.0;
  double max_accel_mps2 = 1.5;
  double max_yaw_rate_rps = 1.5;
  double max_yaw_accel_rps2 = 3.0;
};

enum class StartPlacement : uint8_t {
  kRandom,  // anywhere on the walkable, connected free ground (any floor), not overlapping
  kFar,     // spread as far apart as possible (farthest-point sampling over random candidates)
  kNear,    // all within near_radius_m of the first robot
};

// Explored-volume metric: a voxel counts once any robot's lidar observed it (a ray passed through it or
// hit in it) within coverage_range_m.
struct CoverageConfig {
  double voxel_m = 1.0;
  double coverage_range_m = 15.0;
  // Traverse every k-th lidar column: at 3 (3 degrees) neighbouring rays are under one 1 m voxel apart
  // out to 19 m, so little is missed, at a third of the cost (measured in docs/sim.md). 1 = every ray.
  int column_stride = 3;
};

struct ScenarioConfig {
  // "rooms", "loop", "campus-patch", "campus", "garage", or "mesh:<file>" (OBJ/STL/PLY/DAE).
  std::string world = "rooms";
  double size_scale = 1.0;  // horizontal size factor for generated worlds (campus and garage; 0.2..2)
  int robots = 3;
  uint64_t seed = 1;        // world, start poses and all noise derive from it
  StartPlacement start_placement = StartPlacement::kRandom;
  double near_radius_m = 15.0;
  double min_start_separation_m = 3.0;
  double physics_dt_s = 0.01;
  // Cast lidar rays on two threads (the caller and one helper). Results are identical either way.
  bool parallel_lidar = true;
  LidarConfig lidar;
  OdometryDriftConfig odometry;
  VehicleConfig vehicle;
  CoverageConfig coverage;
  // Explicit start poses {x, y, z, yaw} (W), one per robot, instead of drawing them from the seed; z
  // picks the floor (the drivable surface nearest to it in that column). Tests and scripted scenarios.
  std::vector<std::array<double, 4>> explicit_starts;
  // Only for mesh worlds: the mesh is in metres, z up; its bounding box bounds the world. Start poses are
  // drawn from drivable ground inside this rectangle (x0 y0 x1 y1, mesh frame); all zero means anywhere.
  double mesh_start_region[4] = {0, 0, 0, 0};
};

// Throws ScenarioError naming the first bad field. Does not touch the file system (mesh files are
// checked when the world is built).
void validate(const ScenarioConfig& config);

const char* to_string(StartPlacement placement);
// Parses "random", "far", "near"; throws ScenarioError naming `field` otherwise.
StartPlacement parse_start_placement(const std::string& text, const char* field);

}  // namespace muitare::sim
