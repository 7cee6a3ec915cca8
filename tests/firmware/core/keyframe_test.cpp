// Keyframe selection spacing, quantization bound, the bounded outbox and the token bucket.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "firmware/core/keyframe/keyframe_outbox.hpp"
#include "firmware/core/keyframe/keyframe_record.hpp"
#include "firmware/core/keyframe/keyframe_selector.hpp"
#include "firmware/core/link/token_bucket.hpp"
#include "shared/protocol/keyframe_codec.hpp"

namespace muitare::firmware {
namespace {

Pose3f pose(float x, float y, float yaw) {
  Pose3f p;
  p.t = Vec3f{x, y, 0};
  p.q = Quatf{std::cos(yaw / 2), 0, 0, std::sin(yaw / 2)};
  return p;
}

TEST(KeyframeSelector, SpacesKeyframesByDistance) {
  KeyframeSelector s;
  KeyframeConfig c;
  c.min_distance_m = 1.0f;
  c.min_rotation_rad = 10.0f;  // effectively off
  s.configure(c);
  std::vector<float> taken;
  for (int i = 0; i <= 1000; ++i) {
    const float x = 0.013f * static_cast<float>(i);  // scans every 1.3 cm of travel
    if (s.select(pose(x, 0, 0))) taken.push_back(x);
  }
  ASSERT_GE(taken.size(), 10u);
  EXPECT_EQ(taken[0], 0.0f);  // the first scan always
  for (size_t i = 1; i < taken.size(); ++i) {
    EXPECT_GE(taken[i] - taken[i - 1], 1.0f - 1e-5f);
    EXPECT_LT(taken[i] - taken[i - 1], 1.0f + 0.014f);
  }
}

TEST(KeyframeSelector, SpacesKeyframesByRotation) {
  KeyframeSelector s;
  KeyframeConfig c;
  c.min_distance_m = 100.0f;
  c.min_rotation_rad = 0.35f;
  s.configure(c);
  std::vector<float> taken;
  for (int i = 0; i <= 600; ++i) {
    const float yaw = 0.01f * static_cast<float>(i);  // turning on the spot
    if (s.select(pose(0, 0, yaw))) taken.push_back(yaw);
  }
  ASSERT_GE(taken.size(), 10u);
  for (size_t i = 1; i < taken.size(); ++i) {
    EXPECT_GE(taken[i] - taken[i - 1], 0.35f - 1e-3f);
    EXPECT_LT(taken[i] - taken[i - 1], 0.35f + 0.011f);
  }
}

TEST(Quantization, ErrorWithinTheStatedBound) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-300.0f, 300.0f);
  float worst = 0;
  for (int i = 0; i < 200000; ++i) {
    const float v = u(rng);
    worst = std::fmax(worst, std::fabs(dequantize_axis(quantize_axis(v)) - v));
  }
  EXPECT_LE(worst, kQuantizationBoundM + 2e-5f);  // plus float rounding at 300 m (ulp 3e-5)
  EXPECT_GT(worst, 0.004f);                        // the bound is tight, not vacuous
}

TEST(Quantization, TheProtocolEncoderReproducesOurCentimetresExactly) {
  // The link dequantizes to float and the protocol codec rounds again: it must give back the same
  // integer for every int16 value, or points would shift by a centimetre. Through the public codec.
  std::vector<Vec3f> pts(config::kPointsPerChunk);
  std::vector<uint8_t> buf(protocol::keyframe_chunk_bytes(config::kPointsPerChunk));
  protocol::KeyframeChunkHeader h;
  h.agent = 1;
  h.session = 1;
  for (int base = -32767; base <= 32767; base += static_cast<int>(config::kPointsPerChunk)) {
    size_t n = 0;
    for (; n < config::kPointsPerChunk && base + static_cast<int>(n) <= 32767; ++n) {
      const float m = dequantize_axis(static_cast<int16_t>(base + static_cast<int>(n)));
      pts[n] = Vec3f{m, -m, m};
    }
    const auto enc = protocol::encode_keyframe_chunk(h, pts.data(), n, buf.data(), buf.size());
    ASSERT_TRUE(enc.ok());
    protocol::KeyframeChunkView v;
    ASSERT_EQ(protocol::decode_keyframe_chunk(buf.data(), *enc, v), Status::kOk);
    for (size_t i = 0; i < n; ++i) {
      int16_t q[3];
      std::memcpy(q, v.points + 6 * i, 6);
      ASSERT_EQ(q[0], base + static_cast<int>(i));
      ASSERT_EQ(q[1], -(base + static_cast<int>(i)));
    }
  }
}

TEST(KeyframeOutbox, DropsTheOldestWhenFullAndStaleOnesAtTheFront) {
  static KeyframeOutbox box;
  KeyframeCounters c;
  box.configure(1000);
  for (uint32_t i = 0; i < config::kKeyframeQueue + 1; ++i) {
    KeyframeRecord& r = box.reserve(c);
    r.id = i;
    r.stamp_us = 100 * i;
    r.count = 2 * config::kPointsPerChunk;  // two chunks
    box.push();
  }
  EXPECT_EQ(c.dropped_queue_full, 1u);
  EXPECT_EQ(c.chunks_dropped, 2u);
  EXPECT_EQ(box.size(), config::kKeyframeQueue);
  KeyframeRecord* front = box.front(150, c);
  ASSERT_NE(front, nullptr);
  EXPECT_EQ(front->id, 1u);  // 0 was pushed out
  box.chunk_sent(c);
  EXPECT_EQ(c.chunks_sent, 1u);
  // Long after: everything left is stale.
  EXPECT_EQ(box.front(100000, c), nullptr);
  EXPECT_EQ(c.dropped_stale, config::kKeyframeQueue);
  EXPECT_EQ(c.chunks_dropped, 2u + 1u + 2u * (config::kKeyframeQueue - 1));
  EXPECT_EQ(box.size(), 0u);
}

TEST(KeyframeOutbox, CountsAKeyframeSentWhenItsLastChunkGoes) {
  static KeyframeOutbox box;
  KeyframeCounters c;
  box.configure(1000000);
  KeyframeRecord& r = box.reserve(c);
  r.stamp_us = 0;
  r.count = config::kPointsPerChunk + 1;  // two chunks
  box.push();
  ASSERT_NE(box.front(1, c), nullptr);
  box.chunk_sent(c);
  EXPECT_EQ(c.sent, 0u);
  ASSERT_NE(box.front(2, c), nullptr);
  box.chunk_sent(c);
  EXPECT_EQ(c.sent, 1u);
  EXPECT_EQ(box.front(3, c), nullptr);
}

TEST(TokenBucket, LimitsTheLongRunRateToTheBudget) {
  TokenBucket b;
  b.configure(10000, 2000, 0);  // 10 kB/s, 2 kB burst
  uint64_t sent = 0;
  for (TimeUs t = 0; t <= 10'000'000; t += 1000) {  // 10 s, polled at 1 kHz
    b.refill(t);
    while (b.try_take(700)) sent += 700;
  }
  // 10 s x 10 kB/s + the initial burst, to within one message.
  EXPECT_LE(sent, 100000u + 2000u);
  EXPECT_GE(sent, 100000u + 2000u - 1400u);
}

TEST(TokenBucket, NeverExceedsItsDepthAndIgnoresTimeGoingBack) {
  TokenBucket b;
  b.configure(1000, 500, 1000);
  b.refill(100000000);
  EXPECT_EQ(b.available_bytes(), 500u);
  EXPECT_TRUE(b.try_take(500));
  EXPECT_FALSE(b.try_take(1));
  b.refill(50);  // backwards: nothing added
  EXPECT_FALSE(b.try_take(1));
  b.refill(100000000 + 1000);  // 1 ms at 1000 B/s = 1 B
  EXPECT_TRUE(b.try_take(1));
  EXPECT_FALSE(b.try_take(1));
}

}  // namespace
}  // namespace muitare::firmware
