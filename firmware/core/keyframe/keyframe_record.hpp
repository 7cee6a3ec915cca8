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
#include "shared/protocol/keyframe_stream.hpp"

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
  uint16_t next_chunk = 0;  // chunks already handed to ISO-TP once (the first pass)
  uint16_t points_per_chunk = config::kPointsPerChunk;  // 1..kPointsPerChunk (LinkConfig)
  bool stream = false;  // sent as stream frames: chunk 0 the head, chunk i >= 1 a 9-point data frame
  // Re-send state (KeyframeOutbox): which chunks the server said it needs no more (KeyframeAck), the
  // re-send rounds done, where the open round is, and when a chunk of this keyframe last went out.
  uint32_t done[8] = {};    // bit i of word i / 32: chunk i acknowledged (256 chunks at most)
  uint16_t done_count = 0;
  uint8_t resend_rounds = 0;
  bool round_open = false;
  uint16_t resend_cursor = 0;
  TimeUs last_sent_us = 0;
  QuantizedPoint points[config::kMaxKeyframePoints];

  uint16_t chunk_count() const {
    if (stream) return protocol::keyframe_stream_chunks_for(count);
    return static_cast<uint16_t>(count == 0 ? 1 : (count + points_per_chunk - 1) / points_per_chunk);
  }
  bool chunk_done(uint16_t i) const { return (done[i / 32] >> (i % 32)) & 1u; }
  bool first_pass_done() const { return next_chunk >= chunk_count(); }
  bool all_done() const { return done_count >= chunk_count(); }
  // Marks chunk i as not needed again; false if it already was.
  bool mark_done(uint16_t i) {
    if (chunk_done(i)) return false;
    done[i / 32] |= 1u << (i % 32);
    ++done_count;
    return true;
  }
  void reset_send_state() {
    next_chunk = 0;
    for (auto& w : done) w = 0;
    done_count = 0;
    resend_rounds = 0;
    round_open = false;
    resend_cursor = 0;
    last_sent_us = 0;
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
