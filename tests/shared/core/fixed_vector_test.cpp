#include "shared/core/fixed_vector.hpp"

#include <gtest/gtest.h>

#include <memory>

namespace muitare {
namespace {

// One function serving every capacity through the capacity-free base.
size_t fill(FixedVectorView<int>& v, int n) {
  size_t accepted = 0;
  for (int i = 0; i < n; ++i)
    if (v.push_back(i) == Status::kOk) ++accepted;
  return accepted;
}

TEST(FixedVector, PushRefusesWhenFullAndCounts) {
  FixedVector<int, 4> v;
  EXPECT_EQ(fill(v, 6), 4u);
  EXPECT_TRUE(v.full());
  EXPECT_EQ(v.overflows(), 2u);
  EXPECT_EQ(v[3], 3);
  FixedVector<int, 16> w;
  EXPECT_EQ(fill(w, 6), 6u);
  EXPECT_EQ(w.overflows(), 0u);
}

TEST(FixedVector, CopyResizeAndSwapRemove) {
  FixedVector<int, 8> v;
  fill(v, 5);
  FixedVector<int, 8> c = v;
  EXPECT_EQ(c.size(), 5u);
  c.swap_remove(1);
  EXPECT_EQ(c.size(), 4u);
  EXPECT_EQ(c[1], 4);
  EXPECT_EQ(c.resize(9), Status::kNoSpace);
  EXPECT_EQ(c.resize(2), Status::kOk);
  EXPECT_EQ(c.size(), 2u);
  EXPECT_EQ(c.resize(6), Status::kOk);
  EXPECT_EQ(c[5], 0);
}

TEST(FixedVector, DestroysElements) {
  auto counter = std::make_shared<int>(0);
  {
    FixedVector<std::shared_ptr<int>, 3> v;
    ASSERT_EQ(v.push_back(counter), Status::kOk);
    ASSERT_EQ(v.push_back(counter), Status::kOk);
    EXPECT_EQ(counter.use_count(), 3);
    v.pop_back();
    EXPECT_EQ(counter.use_count(), 2);
  }
  EXPECT_EQ(counter.use_count(), 1);
}

TEST(FixedVector, AssignIsAllOrNothing) {
  FixedVector<int, 3> v;
  fill(v, 2);
  const int many[] = {7, 8, 9, 10};
  EXPECT_EQ(v.assign(many, many + 4), Status::kNoSpace);
  EXPECT_EQ(v.size(), 2u);
  EXPECT_EQ(v.assign(many, many + 3), Status::kOk);
  EXPECT_EQ(v[2], 9);
}

TEST(FixedVectorDeath, IndexOutOfRangeAsserts) {
  FixedVector<int, 2> v;
  EXPECT_DEATH(static_cast<void>(v[0]), "assertion failed");
}

}  // namespace
}  // namespace muitare
