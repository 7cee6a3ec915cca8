#include "shared/core/ring_buffer.hpp"

#include <gtest/gtest.h>

namespace muitare {
namespace {

TEST(RingBuffer, FifoOrderAcrossWrap) {
  RingBuffer<int, 3> r;
  for (int round = 0; round < 5; ++round) {
    EXPECT_EQ(r.push(round * 10), Status::kOk);
    EXPECT_EQ(r.push(round * 10 + 1), Status::kOk);
    int out = -1;
    EXPECT_EQ(r.pop(out), Status::kOk);
    EXPECT_EQ(out, round * 10);
    EXPECT_EQ(r.pop(out), Status::kOk);
    EXPECT_EQ(out, round * 10 + 1);
  }
  int out;
  EXPECT_EQ(r.pop(out), Status::kEmpty);
}

TEST(RingBuffer, PushRefusesWhenFullOverwriteDropsOldest) {
  RingBuffer<int, 2> r;
  EXPECT_EQ(r.push(1), Status::kOk);
  EXPECT_EQ(r.push(2), Status::kOk);
  EXPECT_EQ(r.push(3), Status::kNoSpace);
  EXPECT_EQ(r.overflows(), 1u);
  EXPECT_EQ(r.front(), 1);
  r.push_overwrite(4);
  EXPECT_EQ(r.overwritten(), 1u);
  EXPECT_EQ(r.at(0), 2);
  EXPECT_EQ(r.at(1), 4);
}

}  // namespace
}  // namespace muitare
