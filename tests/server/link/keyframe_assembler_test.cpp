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

TEST(KeyframeAssembler, NewerCompleteKeyframeSupersedesAnIncompleteOne) {
  KeyframeAssembler a(100.0);
  std::vector<uint8_t> b0, b1;
  a.add(make_chunk(b0, 1, 0, 2, 3), 0.0);
  a.add(make_chunk(b1, 2, 0, 1, 3), 0.1);
  const auto ready = a.take_ready(0.1);
  ASSERT_EQ(ready.size(), 2u);
  EXPECT_EQ(ready[0].id, 1u);
  EXPECT_EQ(ready[1].id, 2u);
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
