// One robot's drive controller as a CAN node (hardware-in-loop): the protocol side of the motor
// controller the agent's CanDrive talks to. A state machine without a clock inside: frames and the time
// come in as arguments, frames go out through a can::Port (try-once sends, failures counted), and the
// velocity the vehicle should hold comes out of target().
//
//   on_frame(f, now)       VelocityCommand from its agent (decoded, clamped, counted), a broadcast
//                          emergency stop; anything else addressed to the drive is counted and ignored
//   step(now, odometry, imu)  command timeout, stall detection, WheelOdometry every odometry_period_us
//                          (the velocity along the base's x axis of the drifting odometry model over the
//                          period, in 3D, so the agent's integrator reproduces the simulator's noisy
//                          odometry on slopes too), with an Attitude frame of the same stamp just before
//                          it when an IMU sample is given (the board's IMU), DriveStatus every
//                          status_period_us and at once on a change of state or faults
//
// Time is the simulator's (sim/hil paces it to CLOCK_MONOTONIC); the WheelOdometry stamp is its
// milliseconds modulo 65536, as the protocol's drive clock.
#pragma once

#include <cstdint>

#include "shared/can/can_port.hpp"
#include "shared/core/geometry.hpp"
#include "shared/protocol/ids.hpp"
#include "shared/protocol/messages.hpp"
#include "sim/hil/imu_model.hpp"

namespace muitare::sim::hil {

struct DriveNodeConfig {
  protocol::NodeId agent = 1;             // the agent this drive belongs to; the drive is drive_node_of(agent)
  uint16_t default_timeout_ms = 200;      // used when a command says timeout 0 ("the drive's own default")
  float max_forward_mps = 3.0f;           // the vehicle's limits (sim VehicleConfig); larger commands clamp
  float max_yaw_rate_rps = 1.5f;
  TimeUs odometry_period_us = 20'000;     // 50 Hz WheelOdometry
  TimeUs status_period_us = 100'000;      // 10 Hz DriveStatus (plus one at every change)
  float stall_command_mps = 0.1f;         // stalled: commanded at least this ...
  float stall_speed_mps = 0.05f;          // ... while truly moving slower than this ...
  TimeUs stall_after_us = 500'000;        // ... for this long
  uint16_t supply_mv = 24'000;            // reported supply voltage
};

// Everything the drive saw and did; hostile input shows up here, never as a crash.
struct DriveCounters {
  uint64_t commands_applied = 0;     // VelocityCommands accepted (hold included)
  uint64_t commands_malformed = 0;   // addressed to us, failed to decode (length, version, reserved bits)
  uint64_t commands_clamped = 0;     // accepted, speed or yaw rate beyond the vehicle's limits: clamped
  uint64_t commands_rejected = 0;    // non-finite speeds (only possible through apply()), or a wrong source
  uint64_t frames_unknown = 0;       // addressed to us but not a message a drive takes
  uint64_t timeouts = 0;             // command timeouts (transitions into kCommandTimeout)
  uint64_t stalls = 0;               // onsets of the stall fault
  uint64_t emergency_stops = 0;      // broadcast emergency stops obeyed
  uint64_t odometry_sent = 0;
  uint64_t attitude_sent = 0;
  uint64_t status_sent = 0;
  uint64_t tx_failures = 0;          // sends the port refused (no space / error)
};

// The vehicle's odometry (drifting, as the simulator's odometry model gives it) in a gravity-aligned
// frame fixed at its start (z up; yaw and pitch of the base in the ZYX convention, positive pitch =
// nose down), and its true speed (for the stall fault). z = pitch = 0 is planar odometry.
struct OdometrySample {
  double x = 0, y = 0, z = 0;     // metres
  double yaw = 0, pitch = 0;      // radians
  double true_speed_mps = 0;      // magnitude of the true base velocity
};

// The velocity the vehicle should be driven at (sim: set_velocity_command).
struct WheelTarget {
  float forward_mps = 0;
  float yaw_rate_rps = 0;
};

class DriveNode {
 public:
  DriveNode(can::Port& port, const DriveNodeConfig& config);

  protocol::NodeId node() const { return node_; }
  // A frame from the bus. Returns true when it was for this drive (addressed to it, or a broadcast
  // control command), whatever its content.
  bool on_frame(const can::Frame& frame, TimeUs now_us);
  // A decoded command as if it came over the bus (its checks and counters apply).
  void apply(const protocol::VelocityCommand& command, TimeUs now_us);
  // Timeouts, stall detection and the frames due at now_us; with an IMU sample, an Attitude frame with
  // every WheelOdometry.
  void step(TimeUs now_us, const OdometrySample& odometry, const ImuSample* imu = nullptr);

  WheelTarget target() const;
  protocol::DriveState state() const { return state_; }
  uint16_t faults() const { return faults_; }
  const DriveCounters& counters() const { return counters_; }

 private:
  void send_status(TimeUs now_us);
  void send_odometry(TimeUs now_us, const OdometrySample& odometry, const ImuSample* imu);
  void send(const can::Frame& frame, uint64_t& sent_counter);

  can::Port& port_;
  DriveNodeConfig config_;
  protocol::NodeId node_;
  protocol::DriveState state_ = protocol::DriveState::kDisabled;
  uint16_t faults_ = 0;
  WheelTarget commanded_;
  uint16_t last_seq_ = 0;
  TimeUs command_deadline_us_ = 0;  // when the current command times out
  bool estop_ = false;
  bool slow_ = false;               // in a "commanded but not moving" stretch ...
  TimeUs slow_since_us_ = 0;        // ... since then
  // Last published status (a change sends at once) and schedule.
  protocol::DriveState sent_state_ = protocol::DriveState::kDisabled;
  uint16_t sent_faults_ = 0;
  bool status_ever_sent_ = false;
  TimeUs next_status_us_ = 0;
  // Odometry publication: the pose at the previous frame, for the increment.
  bool have_odometry_ = false;
  OdometrySample last_odometry_;
  TimeUs last_odometry_us_ = 0;
  TimeUs next_odometry_us_ = 0;
  uint8_t odometry_seq_ = 0;
  DriveCounters counters_;
};

}  // namespace muitare::sim::hil
