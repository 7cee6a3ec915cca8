// Little-endian byte access for the codecs (internal to shared/protocol). memcpy-based, so unaligned
// buffers are fine on every target; both targets (x86-64, Cortex-M4) are little-endian.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "shared/core/geometry.hpp"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the wire format is little-endian; so is every target");

namespace muitare::protocol::wire {

inline void put_u16(uint8_t* p, uint16_t v) { std::memcpy(p, &v, 2); }
inline void put_u32(uint8_t* p, uint32_t v) { std::memcpy(p, &v, 4); }
inline void put_u64(uint8_t* p, uint64_t v) { std::memcpy(p, &v, 8); }
inline void put_f32(uint8_t* p, float v) { std::memcpy(p, &v, 4); }
inline uint16_t get_u16(const uint8_t* p) { uint16_t v; std::memcpy(&v, p, 2); return v; }
inline uint32_t get_u32(const uint8_t* p) { uint32_t v; std::memcpy(&v, p, 4); return v; }
inline uint64_t get_u64(const uint8_t* p) { uint64_t v; std::memcpy(&v, p, 8); return v; }
inline float get_f32(const uint8_t* p) { float v; std::memcpy(&v, p, 4); return v; }

// A pose as 28 bytes: translation x, y, z then quaternion w, x, y, z, float32 each (the keyframe
// chunk's and the stream head's layout).
inline constexpr size_t kPoseBytes = 28;
inline void put_pose(uint8_t* p, const Pose3f& pose) {
  const float v[7] = {pose.t.x, pose.t.y, pose.t.z, pose.q.w, pose.q.x, pose.q.y, pose.q.z};
  for (int i = 0; i < 7; ++i) put_f32(p + 4 * i, v[i]);
}
inline Pose3f get_pose(const uint8_t* p) {
  Pose3f pose;
  pose.t = {get_f32(p), get_f32(p + 4), get_f32(p + 8)};
  pose.q = {get_f32(p + 12), get_f32(p + 16), get_f32(p + 20), get_f32(p + 24)};
  return pose;
}

// Rounds v / step to the nearest integer and saturates into [lo, hi]; NaN gives 0. Single precision on
// purpose: the Cortex-M4 FPU has no doubles, and float division is exact enough (the error in v / step
// is below 0.005 steps for |v / step| < 2^16).
inline int32_t quantize(float v, float step, int32_t lo, int32_t hi) {
  if (std::isnan(v)) return 0;
  const float q = std::nearbyint(v / step);
  if (q < static_cast<float>(lo)) return lo;
  if (q > static_cast<float>(hi)) return hi;
  return static_cast<int32_t>(q);
}

}  // namespace muitare::protocol::wire
