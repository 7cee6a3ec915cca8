// `muitare-sim hil`: the simulated world in real time as the robots' hardware on a CAN bus. Per robot k
// (agent node k): its drive controller node (sim/hil/drive_node.hpp) at protocol::drive_node_of(k), and its
// lidar through a LidarOutput (VLP-16 UDP packets). The loop paces 10 ms physics steps to CLOCK_MONOTONIC,
// reads the bus between steps (bounded per read, so a flood cannot stall it), says when it cannot keep
// real time, and leaves the ground truth (sim/hil/ground_truth_log.hpp) and a top view of the true paths.
#pragma once

#include <csignal>
#include <cstdint>
#include <memory>
#include <string>

#include "sim/hil/drive_bus.hpp"
#include "sim/hil/imu_model.hpp"
#include "sim/hil/lidar_output.hpp"
#include "sim/scenario_config.hpp"

namespace muitare::sim::hil {

struct HilConfig {
  ScenarioConfig scenario;        // world, robots (= agents), seed, lidar
  std::string bus;                // socketcan:IF or bus:NAME
  double duration_s = 0;          // simulated seconds; 0 = until stopped
  std::string ground_truth_path;  // "" = none
  std::string picture_path;       // trajectories.png; "" = none
  bool progress = false;          // a progress line on stderr each second (a terminal)
  DriveNodeConfig drive;          // agent is set per robot; limits from scenario.vehicle
  bool imu_enabled = true;        // the drives send Attitude from their IMU (false: planar robots)
  ImuConfig imu;                  // its noise (seeded from scenario.seed)
  double slow_warning_factor = 0.9;  // warn when a 5 s window achieves less than this
  size_t max_frames_per_read = 512;  // bus frames read before the loop looks at the clock again
};

struct HilSummary {
  double sim_s = 0, wall_s = 0, realtime_factor = 0;
  uint64_t lag_resets = 0;     // times the loop was over 250 ms behind real time and dropped the debt
  int slow_windows = 0;        // 5 s windows below slow_warning_factor
  double explored_m3 = 0, explorable_m3 = 0;
  DriveBusCounters bus;
  DriveCounters drives;
  LidarOutputCounters lidar;
  bool files_written = true;   // false when the ground truth or the picture could not be written
};

class HilRun {
 public:
  // Builds the world and opens the bus; throws ScenarioError (bad scenario) or std::runtime_error (bus).
  HilRun(const HilConfig& config, std::unique_ptr<LidarOutput> lidar);
  ~HilRun();
  // Runs until *stop becomes nonzero (a signal handler sets it) or duration_s; then writes the files.
  HilSummary run(const volatile std::sig_atomic_t* stop);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// CLOCK_REALTIME in seconds (the ground truth's clock).
double unix_now_s();

}  // namespace muitare::sim::hil
