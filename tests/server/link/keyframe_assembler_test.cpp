#include "server/link/keyframe_assembler.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace muitare::server {
namespace {

// Encodes a chunk and decodes it back into a view (the view points into `bytes`).
protocol::KeyframeChunkView make_chunk(std::vector<uint8_t>& bytes, uint32_t id, uint16_t index, uint16_t count,
                                       size_t points, uint16_t session = 1) {
  protocol::KeyframeChunkHeader h;
  h.agent = 2;
  h.session = session;
  h.keyframe_id = id;
  h.chunk_index = index;
  h.chunk_count = count;
  h.stamp_us = 1000 * id;
  h.T_A_S.t = {1.0f * id, 2.0f, 0.5f};
  std::vector<Vec3f> pts(points);
  for (size_t i = 0; i < points; ++i) pts[i] = {0.01f * static_cast<float>(i), 1.0f, static_cast<float>(index)};
  bytes.assign(protocol::keyframe_chunk_bytes(points), 0);
  auto n = protocol::encode_keyframe_chunk(h, pts.data(), points, bytes.data(), bytes.size());
  EXPECT_TRUE(n.ok());
  protocol::KeyframeChunkView v;
  EXPECT_EQ(protocol::decode_keyframe_chunk(bytes.data(), *n, v), Status::kOk);
  return v;
}

TEST(KeyframeAssembler, CompleteKeyframeIsDeliveredWithAllPoints) {
  KeyframeAssembler a(2.0);
  std::vector<uint8_t> b0, b1;
  a.add(make_chunk(b0, 7, 0, 2, 10), 0.0);
  EXPECT_TRUE(a.take_ready(0.1).empty());
  a.add(make_chunk(b1, 7, 1, 2, 5), 0.2);
  const auto ready = a.take_ready(0.2);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_EQ(ready[0].id, 7u);
  EXPECT_EQ(ready[0].agent, 2);
  EXPECT_EQ(ready[0].points_S.size(), 15u);
  EXPECT_NEAR(ready[0].T_A_S.translation().x(), 7.0, 1e-6);
  EXPECT_EQ(a.counters().keyframes_complete, 1u);
}

TEST(KeyframeAssembler, LostChunkLosesOnlyItsPoints) {
  KeyframeAssembler a(2.0);
  std::vector<uint8_t> b0, b1, b2;
  a.add(make_chunk(b0, 3, 0, 3, 10), 0.0);
  a.add(make_chunk(b2, 3, 2, 3, 4), 0.0);  // chunk 1 lost
  EXPECT_TRUE(a.take_ready(1.0).empty());
  const auto ready = a.take_ready(2.5);  // timed out
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_EQ(ready[0].points_S.size(), 14u);
  EXPECT_EQ(a.counters().keyframes_partial, 1u);
  EXPECT_EQ(a.counters().chunks_missing, 1u);
  a.add(make_chunk(b1, 3, 1, 3, 6), 3.0);  // the late chunk is stale now
  EXPECT_EQ(a.counters().stale_chunks, 1u);
  EXPECT_TRUE(a.take_ready(10.0).empty());
}

// Session 5: the agent re-sends missing chunks newest keyframe first, so a complete newer keyframe no
// longer ends an older one; a chunk of a keyframe two ids newer (the agent holds two) does.
TEST(KeyframeAssembler, AnIncompleteKeyframeWaitsUntilTheAgentCanNoLongerBeSendingIt) {
  KeyframeAssembler a(100.0, 2);
  std::vector<uint8_t> b0, b1, b2, b3;
  a.add(make_chunk(b0, 1, 0, 2, 3), 0.0);
  a.add(make_chunk(b1, 2, 0, 1, 3), 0.1);
  EXPECT_TRUE(a.take_ready(0.1).empty()) << "the complete one waits: keyframes go in id order";
  a.add(make_chunk(b2, 1, 1, 2, 4), 0.3);  // keyframe 1's missing chunk, re-sent after keyframe 2
  auto ready = a.take_ready(0.3);
  ASSERT_EQ(ready.size(), 2u);
  EXPECT_EQ(ready[0].id, 1u);
  EXPECT_EQ(ready[0].points_S.size(), 7u) << "whole, with the late chunk";
  EXPECT_EQ(ready[1].id, 2u);
  // Keyframe 5 stays incomplete; a chunk of keyframe 7 means the agent has let it go.
  std::vector<uint8_t> c0, c1;
  a.add(make_chunk(c0, 5, 0, 2, 3), 1.0);
  EXPECT_TRUE(a.take_ready(1.0).empty());
  a.add(make_chunk(c1, 7, 0, 2, 3), 1.1);
  ready = a.take_ready(1.1);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_EQ(ready[0].id, 5u);
  EXPECT_EQ(a.counters().keyframes_partial, 1u);
}

// The receipt each chunk is answered with (the KeyframeAck): the chunks of its 8-chunk window held,
// all of them once the keyframe was delivered, nothing for an inconsistent chunk.
TEST(KeyframeAssembler, ReceiptsSayWhichChunksOfTheWindowAreHeld) {
  KeyframeAssembler a(100.0);
  std::vector<uint8_t> b[12];
  auto r = a.add(make_chunk(b[0], 4, 0, 10, 2), 0.0);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->agent, 2);
  EXPECT_EQ(r->session, 1);
  EXPECT_EQ(r->keyframe_id, 4u);
  EXPECT_EQ(r->window, 0);
  EXPECT_EQ(r->done, 0b1);
  r = a.add(make_chunk(b[1], 4, 2, 10, 2), 0.0);
  EXPECT_EQ(r->done, 0b101);
  r = a.add(make_chunk(b[2], 4, 9, 10, 2), 0.0);  // window 1: chunks 8, 9
  EXPECT_EQ(r->window, 1);
  EXPECT_EQ(r->done, 0b10);
  r = a.add(make_chunk(b[3], 4, 2, 10, 2), 0.0);  // a duplicate is answered too (its ack may be lost)
  EXPECT_EQ(r->done, 0b101);
  EXPECT_EQ(a.counters().duplicate_chunks, 1u);
  r = a.add(make_chunk(b[4], 4, 3, 11, 2), 0.0);  // claims another chunk count
  EXPECT_FALSE(r);
  for (uint16_t i : {1, 3, 4, 5, 6, 7, 8}) a.add(make_chunk(b[5], 4, i, 10, 2), 0.0);
  ASSERT_EQ(a.take_ready(0.0).size(), 1u);
  r = a.add(make_chunk(b[6], 4, 9, 10, 2), 0.5);  // after delivery: nothing more is wanted
  ASSERT_TRUE(r);
  EXPECT_EQ(r->done, 0xFF);
  EXPECT_EQ(a.counters().stale_chunks, 1u);
}

TEST(KeyframeAssembler, DuplicateAndInconsistentChunksAreCounted) {
  KeyframeAssembler a(100.0);
  std::vector<uint8_t> b0, b0dup, other;
  a.add(make_chunk(b0, 5, 0, 2, 3), 0.0);
  a.add(make_chunk(b0dup, 5, 0, 2, 3), 0.0);
  EXPECT_EQ(a.counters().duplicate_chunks, 1u);
  a.add(make_chunk(other, 5, 1, 3, 3), 0.0);  // claims another chunk count
  EXPECT_EQ(a.counters().inconsistent_chunks, 1u);
}

TEST(KeyframeAssembler, SessionsAreSeparate) {
  KeyframeAssembler a(100.0);
  std::vector<uint8_t> b0, b1;
  a.add(make_chunk(b0, 9, 0, 1, 2, 1), 0.0);
  ASSERT_EQ(a.take_ready(0.0).size(), 1u);
  a.add(make_chunk(b1, 0, 0, 1, 2, 2), 0.0);  // rebooted: ids restart, not stale
  const auto ready = a.take_ready(0.0);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_EQ(ready[0].session, 2u);
}

}  // namespace
}  // namespace muitare::server

// The keyframe stream's receiver (server/link/keyframe_stream_receiver.hpp).
#include "server/link/keyframe_stream_receiver.hpp"

namespace muitare::server {
namespace {

protocol::KeyframeChunkHeader stream_head(uint32_t id, uint16_t chunks) {
  protocol::KeyframeChunkHeader h;
  h.agent = 2;
  h.session = 7;
  h.keyframe_id = id;
  h.chunk_count = chunks;
  h.stamp_us = 1000 + id;
  return h;
}

can::Frame stream_data(uint32_t id, uint16_t index) {
  const int16_t xyz[3] = {static_cast<int16_t>(index), 0, 0};
  return *protocol::encode_keyframe_data(2, 7, id, index, xyz, 1);
}

TEST(KeyframeStreamReceiver, DataBeforeItsHeadWaitsAndThenCompletesTheKeyframe) {
  KeyframeStreamReceiver rx;
  KeyframeAssembler assembler(2.0);
  std::vector<uint16_t> emitted;
  auto emit = [&](const protocol::KeyframeChunkView& c) {
    emitted.push_back(c.header.chunk_index);
    EXPECT_TRUE(assembler.add(c, 0.0).has_value());
  };
  rx.add(stream_data(5, 2), emit);
  rx.add(stream_data(5, 1), emit);
  EXPECT_TRUE(emitted.empty()) << "no head yet: nothing to say where the points are";
  EXPECT_EQ(rx.waiting(), 2u);
  rx.add(*protocol::encode_keyframe_head(stream_head(5, 3), 2), emit);
  EXPECT_EQ(emitted, (std::vector<uint16_t>{0, 2, 1}));
  EXPECT_EQ(rx.waiting(), 0u);
  const auto ready = assembler.take_ready(0.0);
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_EQ(ready[0].points_S.size(), 2u);
  EXPECT_DOUBLE_EQ(ready[0].stamp_s, 1005e-6);
  EXPECT_EQ(assembler.counters().keyframes_complete, 1u);
}

TEST(KeyframeStreamReceiver, HostileAndInconsistentFramesChangeNothing) {
  KeyframeStreamReceiver rx(/*heads_kept=*/2, /*max_waiting=*/3);
  int emitted = 0;
  auto emit = [&](const protocol::KeyframeChunkView&) { ++emitted; };
  rx.add(*protocol::encode_keyframe_head(stream_head(1, 2), 9), emit);
  EXPECT_EQ(emitted, 1);
  protocol::KeyframeChunkHeader other = stream_head(1, 3);  // the same keyframe claimed with another count
  rx.add(*protocol::encode_keyframe_head(other, 9), emit);
  EXPECT_EQ(rx.counters().inconsistent_heads, 1u);
  rx.add(stream_data(1, 2), emit);  // beyond the head's 2 chunks
  EXPECT_EQ(rx.counters().inconsistent_frames, 1u);
  can::Frame bad = stream_data(1, 1);
  bad.data[10] ^= 0x40;
  rx.add(bad, emit);
  EXPECT_EQ(rx.counters().bad_frames, 1u);
  EXPECT_EQ(emitted, 1);
  // A flood of data frames without heads fills the waiting room, then is dropped, counted.
  for (uint16_t i = 1; i <= 10; ++i) rx.add(stream_data(50, i), emit);
  EXPECT_EQ(rx.waiting(), 3u);
  EXPECT_EQ(rx.counters().dropped_waiting, 7u);
  // Heads far newer than the waiting keyframe: its frames will never be completed and go.
  rx.add(*protocol::encode_keyframe_head(stream_head(60, 2), 9), emit);
  EXPECT_EQ(rx.waiting(), 0u);
  EXPECT_EQ(rx.counters().dropped_waiting, 10u);
  EXPECT_EQ(emitted, 2);
}

}  // namespace
}  // namespace muitare::server
