// The simulator's public interface: one Simulation per scenario, stepped in lock-step by its owner.
//
//   ScenarioConfig cfg;  cfg.world = "garage"; cfg.robots = 3; cfg.seed = 7;
//   Simulation sim(cfg);                       // throws ScenarioError naming a bad field
//   while (...) {
//     sim.set_velocity_command(i, v, w);       // what the firmware's trajectory follower drives
//     sim.step();                              // one physics step (cfg.physics_dt_s)
//     for (LidarChunk& c : sim.take_lidar(i)) ...   // the slice of azimuths swept in that step
//   }
//
// Frames: W world (simulator and metrics only); A_i robot i's odometry frame (origin at its true start
// pose, gravity aligned); base (x forward, y left, z up); sensor (the lidar, fixed on the base:
// T_base_sensor). Everything under "Ground truth" is for metrics only: never give it to server or firmware.
#pragma once

#include "shared/core/geometry.hpp"
#include "sim/scenario_config.hpp"
#include "sim/world/world.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <vector>

namespace muitare::sim {

class FreeSpaceGraph;
class RayCaster;
class ExploredVolume;

// The returns of the azimuth slice a spinning lidar swept in one physics step (never spanning two
// revolutions: a step that crosses a revolution boundary gives two chunks).
struct LidarChunk {
  TimeUs stamp_us = 0;              // sim time the slice was cast at (end of the step)
  Pose3f T_Ai_base;                 // odometry pose of the base at stamp_us (drifting, frame A_i)
  std::vector<LidarPoint> points;   // sensor frame; no-return rays are absent
  uint32_t scan_index = 0;          // revolution number (0, 1, ...)
  uint16_t first_column = 0, end_column = 0;  // columns [first, end) of the revolution in this chunk
  bool ends_scan = false;           // this chunk holds the last column of revolution scan_index
};

struct RobotMetrics {
  double distance_m = 0;      // true distance travelled (W)
  int collisions = 0;         // onsets of contact with a wall, obstacle or other robot
  double stuck_time_s = 0;    // time commanded to move (> 0.1 m/s) while moving slower than 0.05 m/s
  int robot_contacts = 0;     // onsets of contact with another robot (of collisions, or from above)
  double robot_contact_s = 0; // time in contact with another robot (a press shows as a long time)
};

class Simulation {
 public:
  explicit Simulation(const ScenarioConfig& config);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  const ScenarioConfig& config() const { return config_; }
  int robot_count() const;

  // Commanded forward speed (m/s) and yaw rate (rad/s, counter-clockwise); held until changed. The
  // vehicle clamps to its limits (3 m/s top speed) and applies its acceleration limits.
  void set_velocity_command(int robot, double forward_mps, double yaw_rate_rps);
  // One physics step; the lidars cast the columns swept during it.
  void step();
  double sim_time() const;   // seconds
  TimeUs sim_time_us() const;

  // Lidar slices produced since the last call for this robot, oldest first.
  std::vector<LidarChunk> take_lidar(int robot);
  // Robot's base pose in its own odometry frame A_i (with the configured drift).
  Pose3f odometry(int robot) const;
  Eigen::Isometry3d odometry_T_Ai_base(int robot) const;
  // The fixed lidar mount.
  Pose3f T_base_sensor() const;
  Eigen::Isometry3d T_base_sensor_iso() const;

  // ---- Ground truth (metrics only) ----
  const World& world() const;
  const FreeSpaceGraph& free_space() const;
  const RayCaster& ray_caster() const;
  Eigen::Isometry3d T_W_Ai(int robot) const;    // true start pose of robot's odometry frame
  Eigen::Isometry3d T_W_base(int robot) const;  // true current pose
  Eigen::Isometry3d T_Ai_Aj(int i, int j) const;
  RobotMetrics robot_metrics(int robot) const;
  // True base positions (W), sampled every 0.1 s sim time, for pictures.
  const std::vector<Eigen::Vector3d>& trajectory(int robot) const;
  const ExploredVolume& explored() const;
  double explored_volume_m3() const;    // every voxel any lidar observed (also above 3 m, over walls)
  double explorable_volume_m3() const;  // reference: free space up to 3 m above the robots' drivable ground
  double explored_explorable_volume_m3() const;  // their intersection: explored / explorable is <= 1

 private:
  struct Impl;
  ScenarioConfig config_;
  std::unique_ptr<Impl> impl_;
};

// Conversions at the boundary to the shared float types.
Pose3f to_pose3f(const Eigen::Isometry3d& T);
Eigen::Isometry3d to_isometry(const Pose3f& p);

}  // namespace muitare::sim
