// Keyframe chunks: one ISO-TP message each, self-describing, so a lost chunk loses only its points.
//
// Byte layout (little-endian, floats IEEE-754 binary32):
//   offset size  field
//    0     1     kind           PayloadKind::kKeyframeChunk (0x01)
//    1     1     version        kKeyframeChunkVersion (1)
//    2     1     agent          node id of the agent, 1..kMaxAgents
//    3     1     flags          reserved, 0
//    4     2     session        the agent's boot id (as in its Heartbeat), nonzero
//    6     2     chunk_index    0..chunk_count-1
//    8     2     chunk_count    1..kMaxChunksPerKeyframe
//   10     2     point_count    0..kMaxPointsPerChunk
//   12     4     keyframe_id    per agent and session, increasing
//   16     8     stamp_us       agent clock, microseconds, time of the keyframe's scan
//   24    12     T_A_S.t        x, y, z: sensor position in the agent frame A_i, metres
//   36    16     T_A_S.q        w, x, y, z: unit quaternion, sensor-to-agent rotation
//   52   6*n     points         int16 x, y, z per point, sensor frame S, kPointResolutionM (1 cm) steps
//   52+6n  4     crc32          CRC-32 (crc32.hpp) of bytes 0 .. 51+6n
//
// Quantization: coordinates round to the nearest centimetre, so each coordinate is within 0.5 cm and
// each point within 0.87 cm (sqrt(3) * 0.5 cm) of the original; the range is +-327.67 m per axis (the
// encoder refuses points outside it rather than clamping them).
#pragma once

#include <cstddef>
#include <cstdint>

#include "shared/core/geometry.hpp"
#include "shared/core/status.hpp"
#include "shared/protocol/payload_kind.hpp"

namespace muitare::protocol {

inline constexpr uint8_t kKeyframeChunkVersion = 1;
inline constexpr size_t kMaxPointsPerChunk = 500;  // a full chunk is 3056 bytes, 49 CAN FD frames
inline constexpr uint16_t kMaxChunksPerKeyframe = 256;
inline constexpr float kPointResolutionM = 0.01f;
inline constexpr float kPointRangeM = 327.67f;     // |coordinate| limit
inline constexpr size_t kKeyframeHeaderBytes = 52;
inline constexpr size_t kKeyframeCrcBytes = 4;

constexpr size_t keyframe_chunk_bytes(size_t point_count) {
  return kKeyframeHeaderBytes + 6 * point_count + kKeyframeCrcBytes;
}
inline constexpr size_t kMaxKeyframeChunkBytes = keyframe_chunk_bytes(kMaxPointsPerChunk);
// Chunks needed for a keyframe of n points (at least 1: an empty keyframe still carries its pose).
constexpr uint16_t keyframe_chunks_for(size_t n_points) {
  return n_points == 0 ? 1 : static_cast<uint16_t>((n_points + kMaxPointsPerChunk - 1) / kMaxPointsPerChunk);
}

struct KeyframeChunkHeader {
  uint8_t agent = 0;
  uint16_t session = 0;
  uint32_t keyframe_id = 0;
  uint16_t chunk_index = 0;
  uint16_t chunk_count = 1;
  uint64_t stamp_us = 0;  // agent clock
  Pose3f T_A_S;           // sensor pose in the agent frame A_i
};

// The pose rule of keyframes on the wire: finite, quaternion unit within 1e-3.
bool valid_keyframe_pose(const Pose3f& p);

// Writes one chunk of `n_points` points (sensor frame, metres) into out[0..cap). Returns the byte
// count, or: kInvalidArgument (header fields out of their ranges, non-finite pose or point, quaternion
// not unit within 1e-3), kOutOfRange (a point beyond kPointRangeM), kNoSpace (cap too small or
// n_points > kMaxPointsPerChunk).
Result<size_t> encode_keyframe_chunk(const KeyframeChunkHeader& header, const Vec3f* points_S,
                                     size_t n_points, uint8_t* out, size_t cap);

// A decoded chunk: the header and a view of the quantized points inside the caller's bytes (valid as
// long as they are).
struct KeyframeChunkView {
  KeyframeChunkHeader header;
  size_t point_count = 0;
  const uint8_t* points = nullptr;  // 6 * point_count bytes, int16 LE x, y, z in cm

  Vec3f point(size_t i) const;                       // metres, sensor frame; i < point_count
  size_t copy_points(Vec3f* out, size_t cap) const;  // returns how many were written
};

// Validates everything: length exact for the point count, kind, version (kBadVersion), agent, session,
// chunk index < count <= kMaxChunksPerKeyframe, point count, reserved flags, finite pose with a unit
// quaternion, CRC (kBadCrc). kMalformed for any other inconsistency.
Status decode_keyframe_chunk(const uint8_t* data, size_t len, KeyframeChunkView& out);

}  // namespace muitare::protocol
