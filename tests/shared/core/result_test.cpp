#include "shared/core/status.hpp"

#include <gtest/gtest.h>

namespace muitare {
namespace {

Result<int> parse_digit(char c) {
  if (c < '0' || c > '9') return Status::kMalformed;
  return c - '0';
}

TEST(Result, CarriesValueOrStatus) {
  auto good = parse_digit('7');
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(*good, 7);
  auto bad = parse_digit('x');
  EXPECT_FALSE(bad.ok());
  EXPECT_EQ(bad.status(), Status::kMalformed);
  EXPECT_STREQ(to_string(bad.status()), "malformed");
}

}  // namespace
}  // namespace muitare
