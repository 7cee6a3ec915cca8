#include "shared/protocol/keyframe_codec.hpp"

#include <cmath>

#include "shared/core/assert.hpp"
#include "shared/protocol/crc32.hpp"
#include "shared/protocol/ids.hpp"
#include "shared/protocol/wire.hpp"

namespace muitare::protocol {
namespace {

bool finite(const Vec3f& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

bool valid_header(const KeyframeChunkHeader& h) {
  return is_agent(h.agent) && h.session != 0 && h.chunk_count >= 1 && h.chunk_count <= kMaxChunksPerKeyframe &&
         h.chunk_index < h.chunk_count && valid_keyframe_pose(h.T_A_S);
}

}  // namespace

bool valid_keyframe_pose(const Pose3f& p) {
  const Quatf& q = p.q;
  if (!finite(p.t) || !std::isfinite(q.w) || !std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z))
    return false;
  const float n2 = q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z;
  return std::fabs(n2 - 1.0f) <= 2e-3f;  // |q| within 1e-3 of 1
}

Result<size_t> encode_keyframe_chunk(const KeyframeChunkHeader& h, const Vec3f* points_S, size_t n_points,
                                     uint8_t* out, size_t cap) {
  if (n_points > kMaxPointsPerChunk) return Status::kNoSpace;
  const size_t total = keyframe_chunk_bytes(n_points);
  if (out == nullptr || cap < total) return Status::kNoSpace;
  if (!valid_header(h) || (n_points > 0 && points_S == nullptr)) return Status::kInvalidArgument;
  for (size_t i = 0; i < n_points; ++i) {
    const Vec3f& p = points_S[i];
    if (!finite(p)) return Status::kInvalidArgument;
    // The rounding limit: anything that rounds to at most 32767 cm fits.
    if (std::fabs(p.x) >= 327.675f || std::fabs(p.y) >= 327.675f || std::fabs(p.z) >= 327.675f)
      return Status::kOutOfRange;
  }
  out[0] = static_cast<uint8_t>(PayloadKind::kKeyframeChunk);
  out[1] = kKeyframeChunkVersion;
  out[2] = h.agent;
  out[3] = 0;
  wire::put_u16(out + 4, h.session);
  wire::put_u16(out + 6, h.chunk_index);
  wire::put_u16(out + 8, h.chunk_count);
  wire::put_u16(out + 10, static_cast<uint16_t>(n_points));
  wire::put_u32(out + 12, h.keyframe_id);
  wire::put_u64(out + 16, h.stamp_us);
  wire::put_pose(out + 24, h.T_A_S);
  uint8_t* p = out + kKeyframeHeaderBytes;
  for (size_t i = 0; i < n_points; ++i, p += 6) {
    wire::put_u16(p + 0, static_cast<uint16_t>(wire::quantize(points_S[i].x, kPointResolutionM, -32767, 32767)));
    wire::put_u16(p + 2, static_cast<uint16_t>(wire::quantize(points_S[i].y, kPointResolutionM, -32767, 32767)));
    wire::put_u16(p + 4, static_cast<uint16_t>(wire::quantize(points_S[i].z, kPointResolutionM, -32767, 32767)));
  }
  wire::put_u32(p, crc32(out, total - kKeyframeCrcBytes));
  return total;
}

Status decode_keyframe_chunk(const uint8_t* data, size_t len, KeyframeChunkView& out) {
  if (data == nullptr || len < keyframe_chunk_bytes(0)) return Status::kMalformed;
  if (data[0] != static_cast<uint8_t>(PayloadKind::kKeyframeChunk)) return Status::kMalformed;
  if (data[1] != kKeyframeChunkVersion) return Status::kBadVersion;
  const size_t n = wire::get_u16(data + 10);
  if (n > kMaxPointsPerChunk || len != keyframe_chunk_bytes(n)) return Status::kMalformed;
  if (wire::get_u32(data + len - kKeyframeCrcBytes) != crc32(data, len - kKeyframeCrcBytes)) return Status::kBadCrc;
  KeyframeChunkHeader h;
  h.agent = data[2];
  h.session = wire::get_u16(data + 4);
  h.chunk_index = wire::get_u16(data + 6);
  h.chunk_count = wire::get_u16(data + 8);
  h.keyframe_id = wire::get_u32(data + 12);
  h.stamp_us = wire::get_u64(data + 16);
  h.T_A_S = wire::get_pose(data + 24);
  if (data[3] != 0 || !valid_header(h)) return Status::kMalformed;
  // -32768 is never written (the encoder is symmetric), so seeing it means the bytes are not ours.
  const uint8_t* p = data + kKeyframeHeaderBytes;
  for (size_t i = 0; i < 3 * n; ++i)
    if (wire::get_u16(p + 2 * i) == 0x8000) return Status::kMalformed;
  out.header = h;
  out.point_count = n;
  out.points = p;
  return Status::kOk;
}

Vec3f KeyframeChunkView::point(size_t i) const {
  MUITARE_ASSERT(i < point_count);
  const uint8_t* p = points + 6 * i;
  return {static_cast<float>(static_cast<int16_t>(wire::get_u16(p + 0))) * kPointResolutionM,
          static_cast<float>(static_cast<int16_t>(wire::get_u16(p + 2))) * kPointResolutionM,
          static_cast<float>(static_cast<int16_t>(wire::get_u16(p + 4))) * kPointResolutionM};
}

size_t KeyframeChunkView::copy_points(Vec3f* out, size_t cap) const {
  const size_t n = point_count < cap ? point_count : cap;
  for (size_t i = 0; i < n; ++i) out[i] = point(i);
  return n;
}

}  // namespace muitare::protocol
