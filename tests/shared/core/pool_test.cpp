#include "shared/core/pool.hpp"

#include <gtest/gtest.h>

namespace muitare {
namespace {

struct Item {
  explicit Item(int v) : value(v) {}
  int value;
};

TEST(Pool, AcquireUntilExhaustedThenReuse) {
  Pool<Item, 3> pool;
  Item* a = pool.acquire(1);
  Item* b = pool.acquire(2);
  Item* c = pool.acquire(3);
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(pool.acquire(4), nullptr);
  EXPECT_EQ(pool.exhausted(), 1u);
  EXPECT_EQ(pool.in_use(), 3u);
  pool.release(b);
  Item* d = pool.acquire(5);
  EXPECT_EQ(d, b);
  EXPECT_EQ(d->value, 5);
  EXPECT_TRUE(pool.owns(a));
  Item outside(0);
  EXPECT_FALSE(pool.owns(&outside));
}

TEST(PoolDeath, ReleasingForeignPointerAsserts) {
  Pool<Item, 2> pool;
  Item outside(0);
  EXPECT_DEATH(pool.release(&outside), "assertion failed");
}

}  // namespace
}  // namespace muitare
