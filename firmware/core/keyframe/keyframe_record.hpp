// A keyframe as the agent keeps it until sent: quantized points in the sensor frame S and the pose
// T_A_S of the sensor in the agent frame A_i at the end of the scan.
//
// Quantization: int16 centimetres per axis (kQuantumM = 0.01 m), rounded to nearest, so each axis is
// off by at most 0.005 m (+ float rounding < 1e-6 m) and a point by at most 0.0087 m; |coordinate| must
// stay below 327 m (the range crop guarantees it: max_range_m <= 300 is enforced at init).
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/config.hpp"
#include "firmware/core/fw_math.hpp"
#include "shared/core/geometry.hpp"

namespace muitare::firmware {

inline constexpr float kQuantumM = 0.01f;
inline constexpr float kQuantizationBoundM = 0.005f;  // per axis, plus < 1e-6 m float rounding

struct QuantizedPoint {
  int16_t x, y, z;  // centimetres, sensor frame
};

struct KeyframeRecord {
  uint32_t id = 0;          // per session, increasing from 0
  TimeUs stamp_us = 0;      // end of scan, agent clock
  Pose3f T_A_S;             // sensor in the agent's odometry frame A_i
  uint16_t count = 0;       // points
  uint16_t next_chunk = 0;  // chunks already handed to ISO-TP
  uint16_t points_per_chunk = config::kPointsPerChunk;  // 1..kPointsPerChunk (LinkConfig)
  QuantizedPoint points[config::kMaxKeyframePoints];

  uint16_t chunk_count() const {
    return static_cast<uint16_t>(count == 0 ? 1 : (count + points_per_chunk - 1) / points_per_chunk);
  }
};

inline int16_t quantize_axis(float metres) {
  return static_cast<int16_t>(fmath::round_to_int(metres * (1.0f / kQuantumM)));
}
inline float dequantize_axis(int16_t q) { return static_cast<float>(q) * kQuantumM; }

inline void quantize(const Vec3f* in, size_t n, QuantizedPoint* out) {
  for (size_t i = 0; i < n; ++i) out[i] = QuantizedPoint{quantize_axis(in[i].x), quantize_axis(in[i].y), quantize_axis(in[i].z)};
}

}  // namespace muitare::firmware
