// A synthetic world for the explore tests and bench: oriented boxes (slabs, walls, pillars, ramps), a
// VLP-16-like lidar by ray casting, ground-truth surface samples for coverage, and a kinematic agent loop
// that follows the planner's paths. The planner sees only scans and poses (oracle frames: M = world).
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <unordered_set>
#include <vector>

#include "server/explore/submap_planner.hpp"

namespace muitare::explore::test {

struct Box {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d half = Eigen::Vector3d::Ones();
  double yaw = 0, pitch = 0;  // rotation about z, then about the rotated y (ramps)
  bool sample_faces = true;    // its vertical faces count in the ground-truth coverage
};

struct Lidar {
  int channels = 16;
  double fov_half_deg = 15;
  double azimuth_step_deg = 2;
  double range_m = 30;
};

class SyntheticWorld {
 public:
  std::vector<Box> boxes;
  Eigen::AlignedBox2d interior;  // where the agents can be: samples outside it do not count

  // Distance to the first hit along a unit direction, or infinity.
  double raycast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_range) const;
  // Points in the sensor frame S (T_W_S: sensor in world); hits also feed `observed` (see below).
  std::vector<Eigen::Vector3f> scan(const Eigen::Isometry3d& T_W_S, const Lidar& lidar, double coverage_range,
                                    std::unordered_set<uint64_t>* observed) const;
  // Ground-truth samples on the vertical faces (z in [z_lo, z_hi] above each box's base), in 0.5 m voxel keys.
  std::vector<uint64_t> surface_samples(double spacing, double z_lo, double z_hi) const;
  static uint64_t sample_key(const Eigen::Vector3d& p);

  // Worlds.
  static SyntheticWorld rooms(double width, double depth, int rooms_x, int rooms_y);  // floor, walls, doors
  static SyntheticWorld two_floors();  // a 30 x 20 m building with two floors joined by a ramp
  // A garage-like deck: width x depth, a pillar grid every `pillar_step` metres, rooms of walls with doors.
  static SyntheticWorld deck(double width, double depth, int rooms_x, int rooms_y, double pillar_step);
};

struct RunResult {
  double coverage = 0;           // observed ground-truth samples / all
  double time_s = 0;             // simulated time until completion (or the limit)
  double time_to_90_s = -1;      // first time coverage reached 90% (-1: never)
  bool complete = false;
  int plans = 0;
  int wall_crossings = 0;        // path segments the agent drove through a box
  std::vector<double> local_ms, global_ms, world_ms;
  // Per plan() call: wall time, and the calling thread's CPU time (what the call computed, without the time
  // it waited for a core: the bench machine is shared, and its load made the wall-time tails).
  std::vector<double> plan_wall_ms, plan_cpu_ms;
  std::vector<double> distance_m;
  double max_z = 0;              // highest ground an agent reached
  std::vector<Eigen::Vector3d> final_positions;
};

struct RunOptions {
  std::vector<Eigen::Vector3d> starts;  // ground positions in the world (= M)
  PlanMode mode = PlanMode::kCooperative;
  double max_time_s = 400;
  double speed_mps = 2.0;
  double dt_s = 0.5;
  double plan_period_s = 1.0;
  Lidar lidar;
  ExploreConfig config;
  bool stop_when_complete = true;
  // When set, every scan given to the planner is appended here (sensor pose in M, points in S).
  std::vector<std::pair<Eigen::Isometry3d, std::vector<Eigen::Vector3f>>>* record = nullptr;
};

RunResult run_exploration(const SyntheticWorld& world, const RunOptions& options);

}  // namespace muitare::explore::test
