#include "sim/cli/flags.hpp"

#include <gtest/gtest.h>

namespace muitare::sim::cli {
namespace {

Flags parse(std::vector<std::string> args, const std::set<std::string>& known) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return Flags(static_cast<int>(argv.size()), argv.data(), known);
}

TEST(Flags, ParsesValuesAndPositionals) {
  const Flags f = parse({"world", "garage", "--seed", "42", "--scale", "0.5"}, {"seed", "scale"});
  ASSERT_EQ(f.positionals().size(), 1u);
  EXPECT_EQ(f.positionals()[0], "garage");
  EXPECT_EQ(f.seed("seed", 1), 42u);
  EXPECT_DOUBLE_EQ(f.number("scale", 1.0, 0.1, 2.0), 0.5);
  EXPECT_EQ(f.integer("robots", 3, 1, 9), 3);
}

TEST(Flags, RejectsUnknownMissingAndBadValues) {
  EXPECT_THROW(parse({"world", "--colour", "red"}, {"seed"}), UsageError);
  EXPECT_THROW(parse({"world", "--seed"}, {"seed"}), UsageError);
  EXPECT_THROW(parse({"w", "--seed", "-3"}, {"seed"}).seed("seed", 1), UsageError);
  EXPECT_THROW(parse({"w", "--seed", "12x"}, {"seed"}).seed("seed", 1), UsageError);
  EXPECT_THROW(parse({"w", "--scale", "nan"}, {"scale"}).number("scale", 1, 0, 2), UsageError);
  EXPECT_THROW(parse({"w", "--scale", "5"}, {"scale"}).number("scale", 1, 0, 2), UsageError);
  EXPECT_THROW(parse({"w", "--robots", "0"}, {"robots"}).integer("robots", 1, 1, 9), UsageError);
  EXPECT_THROW(parse({"w", "--robots", "99999999999999999999"}, {"robots"}).integer("robots", 1, 1, 9), UsageError);
  try {
    parse({"w", "--scale", "abc"}, {"scale"}).number("scale", 1, 0, 2);
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("--scale"), std::string::npos);
  }
}

}  // namespace
}  // namespace muitare::sim::cli
