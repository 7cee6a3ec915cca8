// Pose composition on the plain geometry values (no Eigen on the MCU). Names follow T_target_source.
#pragma once

#include "firmware/core/fw_math.hpp"
#include "shared/core/geometry.hpp"

namespace muitare::firmware {

inline Quatf mul(const Quatf& a, const Quatf& b) {
  return Quatf{a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
               a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

inline Vec3f rotate(const Quatf& q, const Vec3f& v) {
  // v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
  const float tx = 2.0f * (q.y * v.z - q.z * v.y), ty = 2.0f * (q.z * v.x - q.x * v.z),
              tz = 2.0f * (q.x * v.y - q.y * v.x);
  return Vec3f{v.x + q.w * tx + (q.y * tz - q.z * ty), v.y + q.w * ty + (q.z * tx - q.x * tz),
               v.z + q.w * tz + (q.x * ty - q.y * tx)};
}

// T_a_c = T_a_b * T_b_c
inline Pose3f compose(const Pose3f& T_a_b, const Pose3f& T_b_c) {
  const Vec3f r = rotate(T_a_b.q, T_b_c.t);
  return Pose3f{Vec3f{T_a_b.t.x + r.x, T_a_b.t.y + r.y, T_a_b.t.z + r.z}, mul(T_a_b.q, T_b_c.q)};
}

inline float yaw_of(const Quatf& q) {
  return fmath::atan2(2.0f * (q.w * q.z + q.x * q.y), 1.0f - 2.0f * (q.y * q.y + q.z * q.z));
}

inline Pose2f planar(const Pose3f& p) { return Pose2f{p.t.x, p.t.y, yaw_of(p.q)}; }

inline float norm2(const Quatf& q) { return q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z; }

// A pose the odometry could plausibly report: finite, unit quaternion (1%), within 100 km.
inline bool plausible(const Pose3f& p) {
  const float v[7] = {p.t.x, p.t.y, p.t.z, p.q.w, p.q.x, p.q.y, p.q.z};
  for (float f : v)
    if (!fmath::is_finite(f)) return false;
  const float n = norm2(p.q);
  if (n < 0.98f || n > 1.02f) return false;
  return fmath::abs(p.t.x) < 1e5f && fmath::abs(p.t.y) < 1e5f && fmath::abs(p.t.z) < 1e5f;
}

}  // namespace muitare::firmware
