// Keyframe stream frames (shared/protocol/keyframe_stream.hpp): round trips, and every way a frame can
// be wrong is refused with its reason.
#include <gtest/gtest.h>

#include <cstring>
#include <limits>

#include "shared/protocol/keyframe_stream.hpp"
#include "shared/protocol/messages.hpp"

namespace muitare::protocol {
namespace {

KeyframeChunkHeader head_header() {
  KeyframeChunkHeader h;
  h.agent = 3;
  h.session = 0x1234;
  h.keyframe_id = 77;
  h.chunk_index = 0;
  h.chunk_count = keyframe_stream_chunks_for(20);  // 1 + 3
  h.stamp_us = 123456789012ull;
  h.T_A_S.t = {1.5f, -2.25f, 0.4f};
  h.T_A_S.q = {0.70710678f, 0.0f, 0.0f, 0.70710678f};
  return h;
}

TEST(KeyframeStream, HeadRoundTrips) {
  const auto f = encode_keyframe_head(head_header(), 20);
  ASSERT_TRUE(f.ok());
  EXPECT_TRUE(can::is_fd(*f));
  EXPECT_EQ(f->len, kStreamFrameBytes);
  const CanId id = parse_id(f->can_id & CAN_EFF_MASK);
  EXPECT_EQ(id.type, MsgType::kKeyframeHead);
  EXPECT_EQ(id.src, 3);
  EXPECT_EQ(id.dst, kServerNode);
  EXPECT_EQ(id.priority, Priority::kBulk);
  KeyframeStreamFrame m;
  ASSERT_EQ(decode_keyframe_stream(*f, m), Status::kOk);
  EXPECT_TRUE(m.head);
  EXPECT_EQ(m.total_points, 20);
  EXPECT_EQ(m.chunk.point_count, 0u);
  const auto& h = m.chunk.header;
  EXPECT_EQ(h.agent, 3);
  EXPECT_EQ(h.session, 0x1234);
  EXPECT_EQ(h.keyframe_id, 77u);
  EXPECT_EQ(h.chunk_index, 0);
  EXPECT_EQ(h.chunk_count, 4);
  EXPECT_EQ(h.stamp_us, 123456789012ull);
  const KeyframeChunkHeader want = head_header();
  EXPECT_EQ(std::memcmp(&h.T_A_S, &want.T_A_S, sizeof h.T_A_S), 0);
}

TEST(KeyframeStream, DataRoundTripsEveryPointExactly) {
  const int16_t xyz[27] = {1, -1, 0, 32767, -32767, 5, 100, 200, 300, -4, -5, -6, 7, 8, 9,
                           10, 11, 12, 13, 14, 15, 16, 17, 18, -19, -20, -21};
  for (size_t n = 1; n <= kStreamPointsPerFrame; ++n) {
    const auto f = encode_keyframe_data(3, 0x1234, 77, 2, xyz, n);
    ASSERT_TRUE(f.ok()) << n;
    KeyframeStreamFrame m;
    ASSERT_EQ(decode_keyframe_stream(*f, m), Status::kOk) << n;
    EXPECT_FALSE(m.head);
    EXPECT_EQ(m.chunk.header.chunk_index, 2);
    EXPECT_EQ(m.chunk.header.keyframe_id, 77u);
    ASSERT_EQ(m.chunk.point_count, n);
    for (size_t i = 0; i < n; ++i) {
      const Vec3f p = m.chunk.point(i);
      EXPECT_FLOAT_EQ(p.x, static_cast<float>(xyz[3 * i]) * kPointResolutionM);
      EXPECT_FLOAT_EQ(p.y, static_cast<float>(xyz[3 * i + 1]) * kPointResolutionM);
      EXPECT_FLOAT_EQ(p.z, static_cast<float>(xyz[3 * i + 2]) * kPointResolutionM);
    }
  }
}

TEST(KeyframeStream, EncoderRefusesWhatTheDecoderWould) {
  const int16_t xyz[30] = {};
  EXPECT_FALSE(encode_keyframe_data(0, 1, 1, 1, xyz, 1).ok()) << "agent 0 is the server";
  EXPECT_FALSE(encode_keyframe_data(33, 1, 1, 1, xyz, 1).ok());
  EXPECT_FALSE(encode_keyframe_data(3, 0, 1, 1, xyz, 1).ok()) << "session 0";
  EXPECT_FALSE(encode_keyframe_data(3, 1, 1, 0, xyz, 1).ok()) << "index 0 is the head";
  EXPECT_FALSE(encode_keyframe_data(3, 1, 1, 256, xyz, 1).ok());
  EXPECT_FALSE(encode_keyframe_data(3, 1, 1, 1, xyz, 0).ok());
  EXPECT_FALSE(encode_keyframe_data(3, 1, 1, 1, xyz, kStreamPointsPerFrame + 1).ok());
  EXPECT_FALSE(encode_keyframe_data(3, 1, 1, 1, nullptr, 1).ok());
  const int16_t bad[3] = {0, INT16_MIN, 0};
  EXPECT_FALSE(encode_keyframe_data(3, 1, 1, 1, bad, 1).ok());
  KeyframeChunkHeader h = head_header();
  EXPECT_FALSE(encode_keyframe_head(h, 28).ok()) << "more points than 3 data frames hold";
  h.chunk_index = 1;
  EXPECT_FALSE(encode_keyframe_head(h, 20).ok());
  h = head_header();
  h.T_A_S.q = {1.1f, 0, 0, 0};
  EXPECT_FALSE(encode_keyframe_head(h, 20).ok()) << "not a unit quaternion";
  h = head_header();
  h.T_A_S.t.x = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(encode_keyframe_head(h, 20).ok());
  h = head_header();
  h.chunk_count = 0;
  EXPECT_FALSE(encode_keyframe_head(h, 0).ok());
  h.chunk_count = kMaxChunksPerKeyframe + 1;
  EXPECT_FALSE(encode_keyframe_head(h, 0).ok());
}

TEST(KeyframeStream, EverySingleBitFlipIsRejected) {
  const int16_t xyz[27] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27};
  for (const can::Frame& good : {*encode_keyframe_head(head_header(), 20), *encode_keyframe_data(3, 9, 77, 1, xyz, 9)}) {
    for (size_t bit = 0; bit < 8u * good.len; ++bit) {
      can::Frame f = good;
      f.data[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
      KeyframeStreamFrame m;
      EXPECT_NE(decode_keyframe_stream(f, m), Status::kOk) << "bit " << bit;
    }
  }
}

TEST(KeyframeStream, AFrameIsBoundToItsSenderAndItsLayout) {
  const int16_t xyz[3] = {1, 2, 3};
  const can::Frame good = *encode_keyframe_data(3, 9, 77, 1, xyz, 1);
  KeyframeStreamFrame m;
  can::Frame f = good;
  f.can_id = (f.can_id & ~0xFFu) | 4u;  // the same bytes claimed by agent 4
  EXPECT_EQ(decode_keyframe_stream(f, m), Status::kBadCrc);
  f = good;
  f.can_id = (f.can_id & ~0xFFu) | 0x41u;  // by a drive node
  EXPECT_EQ(decode_keyframe_stream(f, m), Status::kMalformed);
  f = good;
  f.can_id = can::make_frame(make_id(Priority::kBulk, 1, MsgType::kKeyframeData, 5, 3), f.data, 64, true).can_id;
  EXPECT_EQ(decode_keyframe_stream(f, m), Status::kMalformed) << "to another agent, not the server";
  f = good;
  f.flags = 0;  // not an FD frame
  EXPECT_EQ(decode_keyframe_stream(f, m), Status::kMalformed);
  f = good;
  f.len = 48;
  EXPECT_EQ(decode_keyframe_stream(f, m), Status::kMalformed);
  f = good;
  f.can_id = can::make_frame(make_id(Priority::kBulk, 2, MsgType::kKeyframeData, kServerNode, 3), f.data, 64, true).can_id;
  EXPECT_EQ(decode_keyframe_stream(f, m), Status::kBadVersion);
  f = good;
  f.can_id = can::make_frame(make_id(Priority::kBulk, 1, MsgType::kHeartbeat, kServerNode, 3), f.data, 64, true).can_id;
  EXPECT_EQ(decode_keyframe_stream(f, m), Status::kUnsupported);
  f = good;
  f.can_id &= ~CAN_EFF_FLAG;
  EXPECT_NE(decode_keyframe_stream(f, m), Status::kOk);
  EXPECT_FALSE(m.head) << "a refused frame leaves the output untouched";
}

TEST(KeyframeStream, DescribeNamesTheFrames) {
  char text[160];
  describe_frame(*encode_keyframe_head(head_header(), 20), text, sizeof text);
  EXPECT_NE(std::strstr(text, "KeyframeHead 3->0"), nullptr) << text;
  EXPECT_NE(std::strstr(text, "chunks=4 points=20"), nullptr) << text;
  const int16_t xyz[3] = {1, 2, 3};
  describe_frame(*encode_keyframe_data(3, 9, 77, 1, xyz, 1), text, sizeof text);
  EXPECT_NE(std::strstr(text, "KeyframeData 3->0 session=9 keyframe=77 chunk=1 points=1"), nullptr) << text;
}

}  // namespace
}  // namespace muitare::protocol
