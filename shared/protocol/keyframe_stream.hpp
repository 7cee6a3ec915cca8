// Keyframe stream frames (session 9): a keyframe as single CAN FD frames, for selective repeat.
//
// Why: a keyframe chunk sent as one ISO-TP message is lost whole with any one of its frames, and every
// try waits for a flow-control round trip. At 10 % frame loss a 160-point chunk (17 frames + flow
// control) arrives 15 % of the time per try, so most keyframes reached the server partial. Here every
// CAN FD frame stands alone: the keyframe's head (pose, stamp, frame count) is "chunk" 0 and each data
// frame with up to 9 points is "chunk" i >= 1, each checked on its own, acknowledged through the same
// KeyframeAck windows as ISO-TP chunks, so the agent re-sends exactly the frames that were lost and no
// frame waits for another. Classic CAN (8-byte frames) keeps the ISO-TP chunks.
//
// Both frames are 64 bytes, identifier make_id(kBulk, kKeyframeStreamVersion, type, server, agent),
// little-endian:
//   KeyframeHead (MsgType::kKeyframeHead)          KeyframeData (MsgType::kKeyframeData)
//   off size field                                 off size field
//    0   2   session (nonzero)                      0   2   session (nonzero)
//    2   4   keyframe id                            2   4   keyframe id
//    6   2   chunk count = 1 + data frames          6   1   chunk index (1..chunk count - 1)
//    8   2   point count (<= 9 * data frames)       7   1   point count n (1..9)
//   10   8   stamp, agent clock, us                 8  6n   points: int16 x, y, z, 1 cm, sensor frame
//   18  12   T_A_S translation x, y, z (float32)   8+6n ..61  zero
//   30  16   T_A_S rotation w, x, y, z (float32)   62   2   low 16 bits of CRC-32 (agent byte, bytes 0..61)
//   46  14   zero
//   60   4   CRC-32 (agent byte, bytes 0..59)
// The agent's node id (the identifier's source) is part of both CRCs, so a frame cannot be taken for
// another agent's. Points are those of keyframe_codec.hpp (same quantization, -32768 never written).
#pragma once

#include <cstddef>
#include <cstdint>

#include "shared/can/can_frame.hpp"
#include "shared/core/status.hpp"
#include "shared/protocol/keyframe_codec.hpp"

namespace muitare::protocol {

inline constexpr uint8_t kKeyframeStreamVersion = 1;
inline constexpr uint8_t kStreamFrameBytes = 64;
inline constexpr size_t kStreamPointsPerFrame = 9;
// Chunks (head + data frames) for a keyframe of n points.
constexpr uint16_t keyframe_stream_chunks_for(size_t n_points) {
  return static_cast<uint16_t>(1 + (n_points + kStreamPointsPerFrame - 1) / kStreamPointsPerFrame);
}

// The head: header.chunk_index must be 0, header.chunk_count the head plus its data frames, and
// `point_count` the keyframe's total (at most 9 per data frame). kInvalidArgument for a header out of
// range or a pose that is not finite with a unit quaternion.
Result<can::Frame> encode_keyframe_head(const KeyframeChunkHeader& header, uint16_t point_count);
// Data frame `index` (1..255) of keyframe `keyframe_id`: n (1..9) points, int16 centimetres x, y, z
// each (3n values). kInvalidArgument for a field out of range or a coordinate of -32768.
Result<can::Frame> encode_keyframe_data(uint8_t agent, uint16_t session, uint32_t keyframe_id, uint16_t index,
                                        const int16_t* xyz_cm, size_t n);

// A decoded stream frame. For a head, `chunk` carries the whole header (index 0) and no points; for a
// data frame, only agent, session, keyframe id and chunk index are known (pose, stamp and count come
// from the head) and `chunk.points` views the frame's bytes.
struct KeyframeStreamFrame {
  bool head = false;
  uint16_t total_points = 0;  // head only
  KeyframeChunkView chunk;
};

// Validates everything: identifier (type, version, source an agent, destination the server), FD length 64, CRC (kBadCrc),
// counts and indices in range, zero padding, finite unit-quaternion pose, no -32768 coordinate
// (kMalformed / kBadVersion / kUnsupported for another message type).
Status decode_keyframe_stream(const can::Frame& f, KeyframeStreamFrame& out);

}  // namespace muitare::protocol
