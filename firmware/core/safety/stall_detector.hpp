// Commanded against measured forward speed and yaw rate: a drive that is told to move or turn and does
// not (pressed against a teammate or a wall the lidar could not see, or a turn on the spot swinging a
// corner into one: turns are not limited by the corridor) is stalled. Works with any drive, in-process or CAN,
// since it reads only the odometry the agent already gets; a drive that reports a stall itself
// (WheelOdometry kWheelStalled, DriveStatus kFaultMotorStall) is ORed in by the agent.
// Both speeds are low-passed over about 0.25 s, so acceleration lag and odometry jitter do not count.
#pragma once

#include "firmware/core/agent_config.hpp"
#include "firmware/core/fw_math.hpp"
#include "shared/core/geometry.hpp"

namespace muitare::firmware {

class StallDetector {
 public:
  void configure(const SafetyConfig& cfg) {
    cfg_ = cfg;
    reset();
  }
  void reset() {
    cmd_ = meas_ = cmd_w_ = meas_w_ = 0.0f;
    stalled_for_ = 0;
    stalled_ = false;
  }
  // commanded_mps: the forward speed commanded for the step that just ended; measured_mps: the odometry's
  // forward speed over it; dt_us its length. Returns true while stalled; onset() once per stall.
  // The same for the yaw rate (commanded_rps, measured_rps; a stall from 0.3 rad/s commanded).
  bool step(float commanded_mps, float measured_mps, TimeUs dt_us, float commanded_rps = 0.0f, float measured_rps = 0.0f) {
    const float dt = static_cast<float>(static_cast<uint32_t>(dt_us)) * 1e-6f;
    const float a = fmath::clamp(dt / 0.25f, 0.0f, 1.0f);
    cmd_ += a * (fmath::abs(commanded_mps) - cmd_);
    meas_ += a * (fmath::abs(measured_mps) - meas_);
    cmd_w_ += a * (fmath::abs(commanded_rps) - cmd_w_);
    meas_w_ += a * (fmath::abs(measured_rps) - meas_w_);
    const bool slow = (cmd_ >= cfg_.stall_min_mps && meas_ < cfg_.stall_ratio * cmd_) ||
                      (cmd_w_ >= kMinYawRps && meas_w_ < cfg_.stall_ratio * cmd_w_ && meas_ < cfg_.stall_min_mps);
    stalled_for_ = slow ? stalled_for_ + dt_us : 0;
    const bool was = stalled_;
    stalled_ = stalled_for_ >= cfg_.stall_time_us;
    onset_ = stalled_ && !was;
    return stalled_;
  }
  bool stalled() const { return stalled_; }
  bool onset() const { return onset_; }

 private:
  static constexpr float kMinYawRps = 0.3f;
  SafetyConfig cfg_{};
  float cmd_ = 0, meas_ = 0, cmd_w_ = 0, meas_w_ = 0;
  TimeUs stalled_for_ = 0;
  bool stalled_ = false, onset_ = false;
};

}  // namespace muitare::firmware
