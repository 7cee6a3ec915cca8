#include "shared/protocol/keyframe_codec.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "shared/protocol/crc32.hpp"

namespace muitare::protocol {
namespace {

KeyframeChunkHeader sample_header() {
  KeyframeChunkHeader h;
  h.agent = 3;
  h.session = 0x4242;
  h.keyframe_id = 123456;
  h.chunk_index = 2;
  h.chunk_count = 5;
  h.stamp_us = 0x0123456789ABCDEFull;
  h.T_A_S.t = {12.5f, -3.25f, 0.4f};
  const float a = 0.3f;
  h.T_A_S.q = {std::cos(a / 2), 0.0f, 0.0f, std::sin(a / 2)};
  return h;
}

std::vector<Vec3f> random_points(size_t n, uint32_t seed, float range = 100.0f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-range, range);
  std::vector<Vec3f> p(n);
  for (auto& v : p) v = {u(rng), u(rng), u(rng)};
  return p;
}

std::vector<uint8_t> encode_ok(const KeyframeChunkHeader& h, const std::vector<Vec3f>& pts) {
  std::vector<uint8_t> buf(kMaxKeyframeChunkBytes);
  auto r = encode_keyframe_chunk(h, pts.data(), pts.size(), buf.data(), buf.size());
  EXPECT_TRUE(r.ok()) << to_string(r.status());
  buf.resize(r.ok() ? *r : 0);
  return buf;
}

void fix_crc(std::vector<uint8_t>& b) {
  const uint32_t c = crc32(b.data(), b.size() - 4);
  std::memcpy(b.data() + b.size() - 4, &c, 4);
}

TEST(KeyframeCodec, SizesAreAsDocumented) {
  EXPECT_EQ(keyframe_chunk_bytes(0), 56u);
  EXPECT_EQ(kMaxKeyframeChunkBytes, 3056u);
  EXPECT_EQ(keyframe_chunks_for(0), 1);
  EXPECT_EQ(keyframe_chunks_for(500), 1);
  EXPECT_EQ(keyframe_chunks_for(501), 2);
  EXPECT_EQ(keyframe_chunks_for(2000), 4);
}

TEST(KeyframeCodec, RoundTripWithinTheStatedBound) {
  const auto h = sample_header();
  const auto pts = random_points(kMaxPointsPerChunk, 1, 327.0f);
  const auto bytes = encode_ok(h, pts);
  ASSERT_EQ(bytes.size(), kMaxKeyframeChunkBytes);
  KeyframeChunkView v;
  ASSERT_EQ(decode_keyframe_chunk(bytes.data(), bytes.size(), v), Status::kOk);
  EXPECT_EQ(v.header.agent, h.agent);
  EXPECT_EQ(v.header.session, h.session);
  EXPECT_EQ(v.header.keyframe_id, h.keyframe_id);
  EXPECT_EQ(v.header.chunk_index, h.chunk_index);
  EXPECT_EQ(v.header.chunk_count, h.chunk_count);
  EXPECT_EQ(v.header.stamp_us, h.stamp_us);
  EXPECT_EQ(v.header.T_A_S.t.x, h.T_A_S.t.x);  // float32 travels exactly
  EXPECT_EQ(v.header.T_A_S.q.w, h.T_A_S.q.w);
  EXPECT_EQ(v.header.T_A_S.q.z, h.T_A_S.q.z);
  ASSERT_EQ(v.point_count, pts.size());
  double worst = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    const Vec3f q = v.point(i);
    const double dx = q.x - pts[i].x, dy = q.y - pts[i].y, dz = q.z - pts[i].z;
    EXPECT_LE(std::fabs(dx), 0.005 + 2e-5);
    EXPECT_LE(std::fabs(dy), 0.005 + 2e-5);
    EXPECT_LE(std::fabs(dz), 0.005 + 2e-5);
    worst = std::max(worst, std::sqrt(dx * dx + dy * dy + dz * dz));
  }
  EXPECT_LE(worst, 0.00866 + 3e-5);
  std::vector<Vec3f> copy(10);
  EXPECT_EQ(v.copy_points(copy.data(), copy.size()), 10u);
  EXPECT_EQ(copy[9].x, v.point(9).x);
}

TEST(KeyframeCodec, EmptyChunkCarriesThePose) {
  const auto bytes = encode_ok(sample_header(), {});
  ASSERT_EQ(bytes.size(), 56u);
  KeyframeChunkView v;
  ASSERT_EQ(decode_keyframe_chunk(bytes.data(), bytes.size(), v), Status::kOk);
  EXPECT_EQ(v.point_count, 0u);
}

TEST(KeyframeCodec, EncoderRefusesWhatItCannotCarry) {
  std::vector<uint8_t> buf(kMaxKeyframeChunkBytes + 100);
  auto h = sample_header();
  auto pts = random_points(10, 2);
  EXPECT_EQ(encode_keyframe_chunk(h, pts.data(), pts.size(), buf.data(), keyframe_chunk_bytes(10) - 1).status(),
            Status::kNoSpace);
  auto many = random_points(kMaxPointsPerChunk + 1, 3);
  EXPECT_EQ(encode_keyframe_chunk(h, many.data(), many.size(), buf.data(), buf.size()).status(), Status::kNoSpace);
  pts[4].y = 327.68f;
  EXPECT_EQ(encode_keyframe_chunk(h, pts.data(), pts.size(), buf.data(), buf.size()).status(), Status::kOutOfRange);
  pts[4].y = NAN;
  EXPECT_EQ(encode_keyframe_chunk(h, pts.data(), pts.size(), buf.data(), buf.size()).status(),
            Status::kInvalidArgument);
  pts[4].y = 0;
  auto bad = h;
  bad.T_A_S.q = {1, 1, 0, 0};  // not unit
  EXPECT_EQ(encode_keyframe_chunk(bad, pts.data(), pts.size(), buf.data(), buf.size()).status(),
            Status::kInvalidArgument);
  bad = h;
  bad.chunk_index = bad.chunk_count;
  EXPECT_EQ(encode_keyframe_chunk(bad, pts.data(), pts.size(), buf.data(), buf.size()).status(),
            Status::kInvalidArgument);
  bad = h;
  bad.agent = 0;
  EXPECT_EQ(encode_keyframe_chunk(bad, pts.data(), pts.size(), buf.data(), buf.size()).status(),
            Status::kInvalidArgument);
  bad = h;
  bad.session = 0;
  EXPECT_EQ(encode_keyframe_chunk(bad, pts.data(), pts.size(), buf.data(), buf.size()).status(),
            Status::kInvalidArgument);
}

TEST(KeyframeCodec, EveryTruncationAndExtensionIsRejected) {
  const auto bytes = encode_ok(sample_header(), random_points(40, 4));
  KeyframeChunkView v;
  for (size_t n = 0; n < bytes.size(); ++n)
    EXPECT_NE(decode_keyframe_chunk(bytes.data(), n, v), Status::kOk) << n;
  auto longer = bytes;
  longer.push_back(0);
  EXPECT_EQ(decode_keyframe_chunk(longer.data(), longer.size(), v), Status::kMalformed);
  EXPECT_EQ(decode_keyframe_chunk(nullptr, 100, v), Status::kMalformed);
}

TEST(KeyframeCodec, EverySingleBitFlipIsRejected) {
  const auto bytes = encode_ok(sample_header(), random_points(20, 5));
  KeyframeChunkView v;
  for (size_t bit = 0; bit < bytes.size() * 8; ++bit) {
    auto b = bytes;
    b[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
    EXPECT_NE(decode_keyframe_chunk(b.data(), b.size(), v), Status::kOk) << bit;
  }
}

TEST(KeyframeCodec, BadVersionKindCountsAndValuesWithAValidCrc) {
  const auto good = encode_ok(sample_header(), random_points(20, 6));
  KeyframeChunkView v;
  auto b = good;
  b[1] = 2;
  fix_crc(b);
  EXPECT_EQ(decode_keyframe_chunk(b.data(), b.size(), v), Status::kBadVersion);
  b = good;
  b[0] = 0x02;
  fix_crc(b);
  EXPECT_EQ(decode_keyframe_chunk(b.data(), b.size(), v), Status::kMalformed);
  b = good;
  b[10] = 0xFF;  // point count 0x..FF: huge, does not match the length
  b[11] = 0xFF;
  fix_crc(b);
  EXPECT_EQ(decode_keyframe_chunk(b.data(), b.size(), v), Status::kMalformed);
  b = good;
  b[8] = 0;  // chunk count 0
  b[9] = 0;
  fix_crc(b);
  EXPECT_EQ(decode_keyframe_chunk(b.data(), b.size(), v), Status::kMalformed);
  b = good;
  const float nan = NAN;
  std::memcpy(b.data() + 28, &nan, 4);  // NaN in the pose
  fix_crc(b);
  EXPECT_EQ(decode_keyframe_chunk(b.data(), b.size(), v), Status::kMalformed);
  b = good;
  b[52] = 0x00;
  b[53] = 0x80;  // -32768 is never encoded
  fix_crc(b);
  EXPECT_EQ(decode_keyframe_chunk(b.data(), b.size(), v), Status::kMalformed);
  b = good;
  b[3] = 1;  // reserved flags
  fix_crc(b);
  EXPECT_EQ(decode_keyframe_chunk(b.data(), b.size(), v), Status::kMalformed);
  b = good;
  b[2] = 0;  // agent 0 is the server
  fix_crc(b);
  EXPECT_EQ(decode_keyframe_chunk(b.data(), b.size(), v), Status::kMalformed);
}

}  // namespace
}  // namespace muitare::protocol
