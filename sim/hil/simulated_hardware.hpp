// The robots' hardware played by the simulator, one physics step at a time, without a clock or a bus
// read inside (the hil loop paces it and reads the bus; tests step it in lock-step on a MemBus): each
// drive node steps at the simulated time (timeouts, stall, its WheelOdometry / Attitude / DriveStatus
// frames: the odometry is the simulator's drifting 3D odometry, the attitude a seeded IMU model's
// measurement of the true pose) and sets its vehicle's velocity, the physics steps, and each lidar's
// slices go to the lidar output.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "sim/hil/drive_bus.hpp"
#include "sim/hil/imu_model.hpp"
#include "sim/hil/lidar_output.hpp"
#include "sim/simulation.hpp"

namespace muitare::sim::hil {

class SimulatedHardware {
 public:
  // drives.size() must equal sim.robot_count(); all three must outlive this. With imu_enabled false the
  // drives send no Attitude (the planar robot of earlier sessions). IMU seeds derive from the scenario's.
  SimulatedHardware(Simulation& sim, DriveBus& drives, LidarOutput& lidar, bool imu_enabled = true,
                    const ImuConfig& imu = ImuConfig{});

  // t_unix_us: CLOCK_REALTIME now, the stamp the lidar packets carry.
  void step(uint64_t t_unix_us);

 private:
  Simulation& sim_;
  DriveBus& drives_;
  LidarOutput& lidar_;
  std::vector<Eigen::Vector3d> last_position_W_;
  bool imu_enabled_;
  std::vector<ImuModel> imus_;
  std::vector<Eigen::Isometry3d> last_T_W_B_;
};

}  // namespace muitare::sim::hil
