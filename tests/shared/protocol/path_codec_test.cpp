#include "shared/protocol/path_codec.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "shared/protocol/crc32.hpp"

namespace muitare::protocol {
namespace {

Path sample_path(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-500.0f, 500.0f);
  Path p;
  p.agent = 2;
  p.flags = kPathFinal | kPathVerification;
  p.session = 0x1111;
  p.sequence = 0xA0B0C0D0;
  p.waypoint_count = static_cast<uint16_t>(n);
  for (size_t i = 0; i < n; ++i)
    p.waypoints[i] = {u(rng), u(rng), u(rng) / 50, static_cast<uint16_t>(rng())};
  return p;
}

std::vector<uint8_t> encode_ok(const Path& p) {
  std::vector<uint8_t> buf(kMaxPathBytes);
  auto r = encode_path(p, buf.data(), buf.size());
  EXPECT_TRUE(r.ok()) << to_string(r.status());
  buf.resize(r.ok() ? *r : 0);
  return buf;
}

void fix_crc(std::vector<uint8_t>& b) {
  const uint32_t c = crc32(b.data(), b.size() - 4);
  std::memcpy(b.data() + b.size() - 4, &c, 4);
}

TEST(PathCodec, RoundTripIsExact) {
  EXPECT_EQ(kMaxPathBytes, 1808u);
  for (size_t n : {size_t{0}, size_t{1}, size_t{17}, kMaxWaypoints}) {
    const Path p = sample_path(n, static_cast<uint32_t>(n));
    const auto b = encode_ok(p);
    ASSERT_EQ(b.size(), path_bytes(n));
    Path d;
    ASSERT_EQ(decode_path(b.data(), b.size(), d), Status::kOk);
    EXPECT_EQ(d.agent, p.agent);
    EXPECT_EQ(d.flags, p.flags);
    EXPECT_EQ(d.session, p.session);
    EXPECT_EQ(d.sequence, p.sequence);
    ASSERT_EQ(d.waypoint_count, n);
    for (size_t i = 0; i < n; ++i) {
      EXPECT_EQ(d.waypoints[i].x, p.waypoints[i].x);
      EXPECT_EQ(d.waypoints[i].y, p.waypoints[i].y);
      EXPECT_EQ(d.waypoints[i].z, p.waypoints[i].z);
      EXPECT_EQ(d.waypoints[i].speed_limit_mm_s, p.waypoints[i].speed_limit_mm_s);
    }
  }
}

TEST(PathCodec, EncoderRefusesBadPaths) {
  std::vector<uint8_t> buf(kMaxPathBytes);
  Path p = sample_path(5, 1);
  EXPECT_EQ(encode_path(p, buf.data(), path_bytes(5) - 1).status(), Status::kNoSpace);
  p.waypoints[3].z = INFINITY;
  EXPECT_EQ(encode_path(p, buf.data(), buf.size()).status(), Status::kInvalidArgument);
  p = sample_path(5, 1);
  p.waypoint_count = kMaxWaypoints + 1;
  EXPECT_EQ(encode_path(p, buf.data(), buf.size()).status(), Status::kInvalidArgument);
  p = sample_path(5, 1);
  p.flags = 0x80;
  EXPECT_EQ(encode_path(p, buf.data(), buf.size()).status(), Status::kInvalidArgument);
  p = sample_path(5, 1);
  p.agent = 0xFF;
  EXPECT_EQ(encode_path(p, buf.data(), buf.size()).status(), Status::kInvalidArgument);
}

TEST(PathCodec, TruncationsBitFlipsAndBadFieldsAreRejected) {
  const Path p = sample_path(9, 2);
  const auto good = encode_ok(p);
  Path d = sample_path(3, 99);
  const Path before = d;
  for (size_t n = 0; n < good.size(); ++n) EXPECT_NE(decode_path(good.data(), n, d), Status::kOk) << n;
  for (size_t bit = 0; bit < good.size() * 8; ++bit) {
    auto b = good;
    b[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
    EXPECT_NE(decode_path(b.data(), b.size(), d), Status::kOk) << bit;
  }
  auto b = good;
  b[1] = 9;
  fix_crc(b);
  EXPECT_EQ(decode_path(b.data(), b.size(), d), Status::kBadVersion);
  b = good;
  b[6] = 0xFF;  // 65535 waypoints
  b[7] = 0xFF;
  fix_crc(b);
  EXPECT_EQ(decode_path(b.data(), b.size(), d), Status::kMalformed);
  b = good;
  b[3] = 0x10;
  fix_crc(b);
  EXPECT_EQ(decode_path(b.data(), b.size(), d), Status::kMalformed);
  b = good;
  const float nan = NAN;
  std::memcpy(b.data() + 12 + 14 * 8 + 4, &nan, 4);  // y of the last waypoint
  fix_crc(b);
  EXPECT_EQ(decode_path(b.data(), b.size(), d), Status::kMalformed);
  b = good;
  b[2] = 0;
  fix_crc(b);
  EXPECT_EQ(decode_path(b.data(), b.size(), d), Status::kMalformed);
  // Nothing above touched the output.
  EXPECT_EQ(d.waypoint_count, before.waypoint_count);
  EXPECT_EQ(d.waypoints[0].x, before.waypoints[0].x);
  EXPECT_EQ(d.sequence, before.sequence);
}

}  // namespace
}  // namespace muitare::protocol
