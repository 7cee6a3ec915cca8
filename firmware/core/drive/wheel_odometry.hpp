// Dead reckoning from the drive's WheelOdometry messages into the pose of the base in the agent
// frame A_i (origin = where the integration started). Integrates over the drive's own stamps
// (uint16 ms, wrapping), so a lost frame costs accuracy, not time; a gap over max_gap_ms (a drive
// reboot, a long outage) is not integrated across. Midpoint heading (second-order) per step.
#pragma once

#include <cstdint>

#include "firmware/core/fw_math.hpp"
#include "shared/core/geometry.hpp"
#include "shared/protocol/messages.hpp"

namespace muitare::firmware {

class WheelOdometryIntegrator {
 public:
  explicit WheelOdometryIntegrator(uint16_t max_gap_ms = 500) : max_gap_ms_(max_gap_ms) {}

  // Returns true when the pose advanced (the first message only sets the time origin).
  bool add(const protocol::WheelOdometry& m) {
    if (!fmath::is_finite(m.forward_mps) || !fmath::is_finite(m.yaw_rate_rps)) return false;
    if (!have_) {
      have_ = true;
      last_ms_ = m.stamp_ms;
      return false;
    }
    const uint16_t dt_ms = static_cast<uint16_t>(m.stamp_ms - last_ms_);
    last_ms_ = m.stamp_ms;
    if (dt_ms == 0 || dt_ms > max_gap_ms_) return false;
    const float dt = static_cast<float>(dt_ms) * 0.001f;
    const float mid = yaw_ + 0.5f * m.yaw_rate_rps * dt;
    float s, c;
    fmath::sincos(mid, s, c);
    x_ += m.forward_mps * dt * c;
    y_ += m.forward_mps * dt * s;
    yaw_ = fmath::wrap_pi(yaw_ + m.yaw_rate_rps * dt);
    return true;
  }

  Pose3f T_A_B() const {
    Pose3f p;
    p.t = Vec3f{x_, y_, 0.0f};
    float s, c;
    fmath::sincos(0.5f * yaw_, s, c);
    p.q = Quatf{c, 0.0f, 0.0f, s};
    return p;
  }
  Pose2f planar() const { return Pose2f{x_, y_, yaw_}; }

 private:
  uint16_t max_gap_ms_;
  bool have_ = false;
  uint16_t last_ms_ = 0;
  float x_ = 0, y_ = 0, yaw_ = 0;
};

}  // namespace muitare::firmware
