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

TEST(KeyframeOutbox, DropsTheOldestWhenFullAndStaleOnes) {
  static KeyframeOutbox box;
  KeyframeCounters c;
  const ResendPolicy off;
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
  box.expire(150, off, c);
  ChunkPick p = box.pick(150, off);
  ASSERT_TRUE(p);
  EXPECT_EQ(p.kf->id, 1u);  // 0 was pushed out
  EXPECT_EQ(p.index, 0u);
  EXPECT_FALSE(p.resend);
  box.chunk_sent(p, 150, c);
  EXPECT_EQ(c.chunks_sent, 1u);
  // Long after: everything left is stale.
  box.expire(100000, off, c);
  EXPECT_FALSE(box.pick(100000, off));
  EXPECT_EQ(c.dropped_stale, config::kKeyframeQueue);
  EXPECT_EQ(c.chunks_dropped, 2u + 1u + 2u * (config::kKeyframeQueue - 1));
  EXPECT_EQ(box.size(), 0u);
}

TEST(KeyframeOutbox, CountsAKeyframeSentWhenItsLastChunkGoes) {
  static KeyframeOutbox box;
  KeyframeCounters c;
  const ResendPolicy off;
  box.configure(1000000);
  KeyframeRecord& r = box.reserve(c);
  r.stamp_us = 0;
  r.count = config::kPointsPerChunk + 1;  // two chunks
  box.push();
  ChunkPick p = box.pick(1, off);
  ASSERT_TRUE(p);
  box.chunk_sent(p, 1, c);
  EXPECT_EQ(c.sent, 0u);
  p = box.pick(2, off);
  ASSERT_TRUE(p);
  EXPECT_EQ(p.index, 1u);
  box.chunk_sent(p, 2, c);
  EXPECT_EQ(c.sent, 1u);
  box.expire(3, off, c);  // without chunk acknowledgement a sent keyframe leaves at once
  EXPECT_EQ(box.size(), 0u);
  EXPECT_FALSE(box.pick(3, off));
  EXPECT_EQ(c.keyframes_given_up, 0u);
}

// --- Chunk acknowledgement and re-send (session 5) -----------------------------------------------
namespace {

KeyframeRecord& queue_keyframe(KeyframeOutbox& box, KeyframeCounters& c, uint32_t id, TimeUs stamp, uint16_t chunks) {
  KeyframeRecord& r = box.reserve(c);
  r.id = id;
  r.stamp_us = stamp;
  r.points_per_chunk = 10;
  r.count = static_cast<uint16_t>(10 * chunks);
  box.push();
  return r;
}

// Sends every first-pass chunk of the queue at `now`; returns how many.
int send_first_pass(KeyframeOutbox& box, KeyframeCounters& c, const ResendPolicy& on, TimeUs now) {
  int n = 0;
  for (ChunkPick p = box.pick(now, on); p && !p.resend; p = box.pick(now, on), ++n) box.chunk_sent(p, now, c);
  return n;
}

ResendPolicy resend_on() {
  ResendPolicy on;
  on.enabled = true;
  on.ack_timeout_us = 100;
  on.rounds = 2;
  return on;
}

}  // namespace

TEST(KeyframeOutbox, ALostChunkIsResentAfterTheAckTimeoutAndTheKeyframeLeavesWhenComplete) {
  static KeyframeOutbox box;
  KeyframeCounters c;
  const ResendPolicy on = resend_on();
  box.configure(1'000'000);
  queue_keyframe(box, c, 5, 0, 3);
  ASSERT_EQ(send_first_pass(box, c, on, 10), 3);
  EXPECT_TRUE(box.acknowledge(5, 0, 0b101, c));  // chunk 1 lost
  EXPECT_EQ(c.chunks_acked, 2u);
  EXPECT_FALSE(box.pick(50, on)) << "no re-send before the ack timeout";
  ChunkPick p = box.pick(110, on);
  ASSERT_TRUE(p);
  EXPECT_TRUE(p.resend);
  EXPECT_EQ(p.index, 1u);
  box.chunk_sent(p, 110, c);
  EXPECT_EQ(c.chunks_resent, 1u);
  EXPECT_FALSE(box.pick(150, on)) << "one copy per round, and the next round waits for the timeout again";
  EXPECT_TRUE(box.acknowledge(5, 0, 0b111, c));
  box.expire(160, on, c);
  EXPECT_EQ(box.size(), 0u);
  EXPECT_EQ(c.keyframes_acked, 1u);
  EXPECT_EQ(c.keyframes_given_up, 0u);
}

TEST(KeyframeOutbox, ResendsAreBoundedByRoundsAndAge) {
  static KeyframeOutbox box;
  KeyframeCounters c;
  const ResendPolicy on = resend_on();  // 2 rounds
  box.configure(1'000'000);
  queue_keyframe(box, c, 1, 0, 2);
  send_first_pass(box, c, on, 0);
  TimeUs t = 0;
  int resent = 0;
  for (int i = 0; i < 20; ++i, t += 200) {  // no ack ever comes
    for (ChunkPick p = box.pick(t, on); p; p = box.pick(t, on)) {
      box.chunk_sent(p, t, c);
      ++resent;
    }
    box.expire(t, on, c);
  }
  EXPECT_EQ(resent, 4) << "2 chunks x 2 rounds";
  EXPECT_EQ(box.size(), 0u);
  EXPECT_EQ(c.keyframes_given_up, 1u);
  // Age: a keyframe past max_age is given up whatever rounds are left.
  box.configure(1000);
  queue_keyframe(box, c, 2, 0, 1);
  send_first_pass(box, c, on, 0);
  box.expire(5000, on, c);
  EXPECT_EQ(box.size(), 0u);
  EXPECT_EQ(c.keyframes_given_up, 2u);
}

TEST(KeyframeOutbox, FirstPassGoesFirstThenTheNewestKeyframesResends) {
  static KeyframeOutbox box;
  KeyframeCounters c;
  const ResendPolicy on = resend_on();
  box.configure(1'000'000);
  queue_keyframe(box, c, 1, 0, 2);
  send_first_pass(box, c, on, 0);  // keyframe 1 sent once, nothing acknowledged
  queue_keyframe(box, c, 2, 1, 2);
  ChunkPick p = box.pick(500, on);
  ASSERT_TRUE(p);
  EXPECT_EQ(p.kf->id, 2u) << "a new keyframe's first pass before any re-send";
  EXPECT_FALSE(p.resend);
  box.chunk_sent(p, 500, c);
  p = box.pick(500, on);
  box.chunk_sent(p, 500, c);
  p = box.pick(500, on);  // keyframe 2's round is not due yet (just sent): keyframe 1's is
  ASSERT_TRUE(p);
  EXPECT_EQ(p.kf->id, 1u);
  EXPECT_TRUE(p.resend);
  p = box.pick(700, on);
  ASSERT_TRUE(p);
  EXPECT_EQ(p.kf->id, 2u) << "both due: the newest first";
  EXPECT_TRUE(p.resend);
}

TEST(KeyframeOutbox, ASupersededKeyframeDropsItsResends) {
  static KeyframeOutbox box;
  KeyframeCounters c;
  const ResendPolicy on = resend_on();
  box.configure(1'000'000);
  for (uint32_t id = 0; id < config::kKeyframeQueue; ++id) {
    queue_keyframe(box, c, id, id, 2);
    send_first_pass(box, c, on, id);
  }
  queue_keyframe(box, c, 9, 10, 2);  // the queue is full: the oldest (waiting for re-sends) goes
  EXPECT_EQ(c.keyframes_given_up, 1u);
  EXPECT_EQ(c.dropped_queue_full, 0u) << "it was sent once: given up, not dropped unsent";
  EXPECT_FALSE(box.acknowledge(0, 0, 0b11, c)) << "its ack comes too late: nothing to apply it to";
  for (TimeUs t = 1000; t < 5000; t += 100)
    for (ChunkPick p = box.pick(t, on); p; p = box.pick(t, on)) {
      EXPECT_NE(p.kf->id, 0u);
      box.chunk_sent(p, t, c);
    }
}

TEST(KeyframeOutbox, StaleDuplicatedAndHostileAcksChangeNothingTheyShouldNot) {
  static KeyframeOutbox box;
  KeyframeCounters c;
  const ResendPolicy on = resend_on();
  box.configure(1'000'000);
  queue_keyframe(box, c, 7, 0, 3);
  ChunkPick p = box.pick(0, on);
  box.chunk_sent(p, 0, c);  // only chunk 0 went out so far
  EXPECT_FALSE(box.acknowledge(8, 0, 0b1, c)) << "unknown keyframe id";
  EXPECT_FALSE(box.acknowledge(7, 1, 0b1, c)) << "window beyond the keyframe's 3 chunks";
  EXPECT_FALSE(box.acknowledge(7, 0, 0b1000, c)) << "chunk index beyond the keyframe";
  EXPECT_FALSE(box.acknowledge(7, 0, 0b10, c)) << "a chunk that never went out cannot have arrived";
  EXPECT_EQ(c.chunks_acked, 0u);
  EXPECT_TRUE(box.acknowledge(7, 0, 0b1, c));
  EXPECT_TRUE(box.acknowledge(7, 0, 0b1, c)) << "a duplicate is harmless";
  EXPECT_EQ(c.chunks_acked, 1u);
  send_first_pass(box, c, on, 10);
  EXPECT_TRUE(box.acknowledge(7, 0, 0b011, c));
  EXPECT_TRUE(box.acknowledge(7, 0, 0b001, c)) << "an older (stale) bitmap clears nothing";
  p = box.pick(200, on);
  ASSERT_TRUE(p);
  EXPECT_EQ(p.index, 2u) << "only the missing chunk goes again";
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
