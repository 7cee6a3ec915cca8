#include "shared/protocol/keyframe_stream.hpp"

#include "shared/protocol/crc32.hpp"
#include "shared/protocol/ids.hpp"
#include "shared/protocol/messages.hpp"
#include "shared/protocol/wire.hpp"

namespace muitare::protocol {
namespace {

constexpr size_t kHeadCrcAt = 60;
constexpr size_t kDataCrcAt = 62;
constexpr size_t kDataPointsAt = 8;

// CRC-32 over the agent's node id followed by bytes [0, n): binds a frame to its sender.
uint32_t frame_crc(uint8_t agent, const uint8_t* data, size_t n) { return crc32(data, n, crc32(&agent, 1)); }

bool all_zero(const uint8_t* p, size_t n) {
  for (size_t i = 0; i < n; ++i)
    if (p[i] != 0) return false;
  return true;
}

can::Frame stream_frame(MsgType type, uint8_t agent, const uint8_t* bytes) {
  return can::make_frame(make_id(Priority::kBulk, kKeyframeStreamVersion, type, kServerNode, agent), bytes,
                         kStreamFrameBytes, true);
}

}  // namespace

Result<can::Frame> encode_keyframe_head(const KeyframeChunkHeader& h, uint16_t point_count) {
  if (!is_agent(h.agent) || h.session == 0 || h.chunk_index != 0 || h.chunk_count < 1 ||
      h.chunk_count > kMaxChunksPerKeyframe || point_count > kStreamPointsPerFrame * (h.chunk_count - 1u) ||
      !valid_keyframe_pose(h.T_A_S))
    return Status::kInvalidArgument;
  uint8_t b[kStreamFrameBytes] = {};
  wire::put_u16(b + 0, h.session);
  wire::put_u32(b + 2, h.keyframe_id);
  wire::put_u16(b + 6, h.chunk_count);
  wire::put_u16(b + 8, point_count);
  wire::put_u64(b + 10, h.stamp_us);
  wire::put_pose(b + 18, h.T_A_S);
  wire::put_u32(b + kHeadCrcAt, frame_crc(h.agent, b, kHeadCrcAt));
  return stream_frame(MsgType::kKeyframeHead, h.agent, b);
}

Result<can::Frame> encode_keyframe_data(uint8_t agent, uint16_t session, uint32_t keyframe_id, uint16_t index,
                                        const int16_t* xyz_cm, size_t n) {
  if (!is_agent(agent) || session == 0 || index < 1 || index >= kMaxChunksPerKeyframe || n < 1 ||
      n > kStreamPointsPerFrame || xyz_cm == nullptr)
    return Status::kInvalidArgument;
  for (size_t i = 0; i < 3 * n; ++i)
    if (xyz_cm[i] == INT16_MIN) return Status::kInvalidArgument;  // never written (keyframe_codec.hpp)
  uint8_t b[kStreamFrameBytes] = {};
  wire::put_u16(b + 0, session);
  wire::put_u32(b + 2, keyframe_id);
  b[6] = static_cast<uint8_t>(index);
  b[7] = static_cast<uint8_t>(n);
  for (size_t i = 0; i < 3 * n; ++i) wire::put_u16(b + kDataPointsAt + 2 * i, static_cast<uint16_t>(xyz_cm[i]));
  wire::put_u16(b + kDataCrcAt, static_cast<uint16_t>(frame_crc(agent, b, kDataCrcAt)));
  return stream_frame(MsgType::kKeyframeData, agent, b);
}

Status decode_keyframe_stream(const can::Frame& f, KeyframeStreamFrame& out) {
  CanId id;
  if (decode_id(f, id) != Status::kOk) return Status::kMalformed;
  if (id.type != MsgType::kKeyframeHead && id.type != MsgType::kKeyframeData) return Status::kUnsupported;
  if (id.version != kKeyframeStreamVersion) return Status::kBadVersion;
  if (!can::is_fd(f) || f.len != kStreamFrameBytes || !is_agent(id.src) || id.dst != kServerNode) return Status::kMalformed;
  const uint8_t* b = f.data;
  KeyframeStreamFrame r;
  KeyframeChunkHeader& h = r.chunk.header;
  h.agent = id.src;
  h.session = wire::get_u16(b + 0);
  h.keyframe_id = wire::get_u32(b + 2);
  if (id.type == MsgType::kKeyframeHead) {
    if (wire::get_u32(b + kHeadCrcAt) != frame_crc(id.src, b, kHeadCrcAt)) return Status::kBadCrc;
    r.head = true;
    h.chunk_index = 0;
    h.chunk_count = wire::get_u16(b + 6);
    r.total_points = wire::get_u16(b + 8);
    h.stamp_us = wire::get_u64(b + 10);
    h.T_A_S = wire::get_pose(b + 18);
    if (h.session == 0 || h.chunk_count < 1 || h.chunk_count > kMaxChunksPerKeyframe ||
        r.total_points > kStreamPointsPerFrame * (h.chunk_count - 1u) || !valid_keyframe_pose(h.T_A_S) ||
        !all_zero(b + 46, kHeadCrcAt - 46))
      return Status::kMalformed;
  } else {
    if (wire::get_u16(b + kDataCrcAt) != static_cast<uint16_t>(frame_crc(id.src, b, kDataCrcAt))) return Status::kBadCrc;
    h.chunk_index = b[6];
    const size_t n = b[7];
    if (h.session == 0 || h.chunk_index < 1 || n < 1 || n > kStreamPointsPerFrame ||
        !all_zero(b + kDataPointsAt + 6 * n, kDataCrcAt - kDataPointsAt - 6 * n))
      return Status::kMalformed;
    for (size_t i = 0; i < 3 * n; ++i)
      if (wire::get_u16(b + kDataPointsAt + 2 * i) == 0x8000) return Status::kMalformed;
    r.chunk.point_count = n;
    r.chunk.points = b + kDataPointsAt;
  }
  out = r;
  return Status::kOk;
}

}  // namespace muitare::protocol
