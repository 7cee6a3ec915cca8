// Chooses which scans become keyframes: the first one, then whenever the base has moved
// min_distance_m or turned min_rotation_rad since the last keyframe (poses of B in A_i), and the next
// scan whatever the motion after force_next() (the agent's "send one now": start, unplanned standstill).
#pragma once

#include "firmware/core/agent_config.hpp"
#include "firmware/core/fw_math.hpp"
#include "firmware/core/pose_math.hpp"

namespace muitare::firmware {

class KeyframeSelector {
 public:
  void configure(const KeyframeConfig& cfg) {
    min_d2_ = cfg.min_distance_m * cfg.min_distance_m;
    // Rotation angle between unit quaternions: |q1 . q2| = cos(angle / 2); no acos needed.
    cos_half_ = fmath::cos(0.5f * cfg.min_rotation_rad);
    have_last_ = false;
    forced_ = false;
  }
  // True when a scan ending at pose T_A_B should become a keyframe; marks it as the new reference.
  bool select(const Pose3f& T_A_B) {
    if (have_last_ && !forced_) {
      const float dx = T_A_B.t.x - last_.t.x, dy = T_A_B.t.y - last_.t.y, dz = T_A_B.t.z - last_.t.z;
      const Quatf& a = last_.q;
      const Quatf& b = T_A_B.q;
      const float dot = fmath::abs(a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z) /
                        fmath::sqrt(norm2(a) * norm2(b));
      if (dx * dx + dy * dy + dz * dz < min_d2_ && dot > cos_half_) return false;
    }
    last_ = T_A_B;
    have_last_ = true;
    forced_ = false;
    return true;
  }
  // The next select() returns true even without motion.
  void force_next() { forced_ = true; }
  bool forced() const { return forced_; }

 private:
  float min_d2_ = 1.0f;
  float cos_half_ = 1.0f;
  bool have_last_ = false;
  bool forced_ = false;
  Pose3f last_{};
};

}  // namespace muitare::firmware
