#include "sim/hil/drive_node.hpp"

#include <cmath>

namespace muitare::sim::hil {

namespace {

double wrap_pi(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a < 0) a += 2.0 * M_PI;
  return a - M_PI;
}

float clamp_abs(float v, float limit, bool& clamped) {
  if (v > limit) {
    clamped = true;
    return limit;
  }
  if (v < -limit) {
    clamped = true;
    return -limit;
  }
  return v;
}

}  // namespace

DriveNode::DriveNode(can::Port& port, const DriveNodeConfig& config)
    : port_(port), config_(config), node_(protocol::drive_node_of(config.agent)) {}

bool DriveNode::on_frame(const can::Frame& frame, TimeUs now_us) {
  protocol::CanId id;
  if (protocol::decode_id(frame, id) != Status::kOk) return false;
  if (id.dst == protocol::kBroadcast && id.type == protocol::MsgType::kControlCommand) {
    protocol::ControlCommand c;
    if (protocol::decode(frame, c) != Status::kOk) return true;  // the agents count broadcast garbage
    if (c.command == protocol::Command::kEmergencyStop) {
      if (!estop_) ++counters_.emergency_stops;
      estop_ = true;
    } else if (c.command == protocol::Command::kClearEmergencyStop) {
      estop_ = false;
      commanded_ = WheelTarget{};  // stay still until the next command
      state_ = protocol::DriveState::kHolding;
    }
    return true;
  }
  if (id.dst != node_) return false;
  if (id.type != protocol::MsgType::kVelocityCommand) {
    ++counters_.frames_unknown;
    return true;
  }
  if (id.src != config_.agent) {  // only its own agent drives it
    ++counters_.commands_rejected;
    return true;
  }
  protocol::VelocityCommand m;
  if (protocol::decode(frame, m) != Status::kOk) {
    ++counters_.commands_malformed;
    faults_ |= protocol::kFaultCommandInvalid;
    return true;
  }
  apply(m, now_us);
  return true;
}

void DriveNode::apply(const protocol::VelocityCommand& m, TimeUs now_us) {
  if (!std::isfinite(m.forward_mps) || !std::isfinite(m.yaw_rate_rps)) {
    ++counters_.commands_rejected;
    faults_ |= protocol::kFaultCommandInvalid;
    return;
  }
  bool clamped = false;
  WheelTarget t;
  t.forward_mps = clamp_abs(m.forward_mps, config_.max_forward_mps, clamped);
  t.yaw_rate_rps = clamp_abs(m.yaw_rate_rps, config_.max_yaw_rate_rps, clamped);
  if (clamped) ++counters_.commands_clamped;
  faults_ &= static_cast<uint16_t>(~protocol::kFaultCommandInvalid);
  commanded_ = m.hold ? WheelTarget{} : t;
  last_seq_ = m.seq;
  const uint16_t timeout_ms = m.timeout_ms != 0 ? m.timeout_ms : config_.default_timeout_ms;
  command_deadline_us_ = now_us + static_cast<TimeUs>(timeout_ms) * 1000u;
  if (!estop_) state_ = m.hold ? protocol::DriveState::kHolding : protocol::DriveState::kRunning;
  ++counters_.commands_applied;
}

WheelTarget DriveNode::target() const {
  if (estop_ || state_ != protocol::DriveState::kRunning) return WheelTarget{};
  return commanded_;
}

void DriveNode::step(TimeUs now_us, const OdometrySample& odometry, const ImuSample* imu) {
  if (estop_) {
    state_ = protocol::DriveState::kEmergencyStop;
  } else if ((state_ == protocol::DriveState::kRunning || state_ == protocol::DriveState::kHolding) &&
             now_us >= command_deadline_us_) {
    state_ = protocol::DriveState::kCommandTimeout;
    commanded_ = WheelTarget{};
    ++counters_.timeouts;
  }

  // Stall: told to move, not moving, for a while (a wall, another robot). The drive keeps obeying
  // commands (the agent may back away); the fault clears once it moves or is told to stop.
  const bool pushing = std::fabs(target().forward_mps) >= config_.stall_command_mps;
  if (pushing && odometry.true_speed_mps < config_.stall_speed_mps) {
    if (!slow_) {
      slow_ = true;
      slow_since_us_ = now_us;
    }
    if (now_us - slow_since_us_ >= config_.stall_after_us && (faults_ & protocol::kFaultMotorStall) == 0) {
      faults_ |= protocol::kFaultMotorStall;
      ++counters_.stalls;
    }
  } else {
    slow_ = false;
    faults_ &= static_cast<uint16_t>(~protocol::kFaultMotorStall);
  }

  if (!have_odometry_ || now_us >= next_odometry_us_) {
    send_odometry(now_us, odometry, imu);
    next_odometry_us_ = (have_odometry_ && next_odometry_us_ + config_.odometry_period_us > now_us)
                            ? next_odometry_us_ + config_.odometry_period_us
                            : now_us + config_.odometry_period_us;
    have_odometry_ = true;
  }
  const bool changed = !status_ever_sent_ || state_ != sent_state_ || faults_ != sent_faults_;
  if (changed || now_us >= next_status_us_) {
    send_status(now_us);
    next_status_us_ = now_us + config_.status_period_us;
  }
}

void DriveNode::send_odometry(TimeUs now_us, const OdometrySample& odometry, const ImuSample* imu) {
  protocol::WheelOdometry m;
  if (have_odometry_ && now_us > last_odometry_us_) {
    // The increment along the base's x axis at mid-interval (heading and pitch): what the agent's
    // midpoint integrator undoes. With z = pitch = 0 this is the planar projection.
    const double dt = static_cast<double>(now_us - last_odometry_us_) * 1e-6;
    const double dyaw = wrap_pi(odometry.yaw - last_odometry_.yaw);
    const double mid = last_odometry_.yaw + 0.5 * dyaw;
    const double pitch_mid = 0.5 * (last_odometry_.pitch + odometry.pitch);
    const double dx = odometry.x - last_odometry_.x, dy = odometry.y - last_odometry_.y;
    const double dz = odometry.z - last_odometry_.z;
    const double cp = std::cos(pitch_mid);
    m.forward_mps =
        static_cast<float>((cp * std::cos(mid) * dx + cp * std::sin(mid) * dy - std::sin(pitch_mid) * dz) / dt);
    m.yaw_rate_rps = static_cast<float>(dyaw / dt);
  }
  m.stamp_ms = static_cast<uint16_t>((now_us / 1000u) & 0xFFFFu);
  if (imu != nullptr) {
    protocol::Attitude a;
    a.roll_rad = static_cast<float>(imu->roll);
    a.pitch_rad = static_cast<float>(imu->pitch);
    a.yaw_rate_rps = static_cast<float>(imu->gyro_z);
    a.stamp_ms = m.stamp_ms;
    send(protocol::encode(a, node_, config_.agent), counters_.attitude_sent);
  }
  m.seq = odometry_seq_++;
  m.flags = (faults_ & protocol::kFaultMotorStall) != 0 ? protocol::kWheelStalled : 0;
  last_odometry_ = odometry;
  last_odometry_us_ = now_us;
  send(protocol::encode(m, node_, config_.agent), counters_.odometry_sent);
}

void DriveNode::send_status(TimeUs now_us) {
  (void)now_us;
  protocol::DriveStatus s;
  s.state = state_;
  s.fault_flags = faults_;
  s.last_cmd_seq = last_seq_;
  s.supply_mv = config_.supply_mv;
  sent_state_ = state_;
  sent_faults_ = faults_;
  status_ever_sent_ = true;
  send(protocol::encode(s, node_, config_.agent), counters_.status_sent);
}

void DriveNode::send(const can::Frame& frame, uint64_t& sent_counter) {
  if (port_.send(frame, 0) == can::SendResult::kSent)
    ++sent_counter;
  else
    ++counters_.tx_failures;
}

}  // namespace muitare::sim::hil
