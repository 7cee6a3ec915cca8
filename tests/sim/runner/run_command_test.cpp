// `muitare-sim run` as a user calls it with bad input: each is a usage error naming the flag (exit 2)
// or, for an output folder that cannot be written, an error with the reason (exit 1); nothing hangs.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/tools/process.hpp"

namespace muitare::testing {
namespace {

TEST(RunCommand, BadInputIsAClearError) {
  const std::string sim = tool("muitare-sim");
  struct Case {
    std::vector<std::string> args;
    int rc;
    std::string says;
  };
  const std::vector<Case> cases = {
      {{"rooms", "--strategy", "greedy"}, 2, "--strategy"},
      {{"rooms", "--agents", "0"}, 2, "agents"},
      {{"rooms", "--agents", "33"}, 2, "agents"},
      {{"rooms", "--corrupt-paths", "1.5"}, 2, "corrupt-paths"},
      {{"rooms", "--stuck-after", "0"}, 2, "stuck-after"},
      {{"rooms", "--agents", "2", "--reboot", "3@10"}, 2, "--reboot"},
      {{"rooms", "--reboot", "x@y"}, 2, "--reboot"},
      {{"rooms", "--bandwidth", "10"}, 2, "bandwidth"},
      {{"rooms", "--time-cap", "0"}, 2, "time-cap"},
      {{"moon"}, 2, "world"},
      {{}, 2, "SCENARIO"},
      {{"rooms", "--agents", "1", "--time-cap", "1", "--out", "/proc/muitare-no-such-dir", "--progress", "off"}, 1,
       "/proc/muitare-no-such-dir"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> argv = {sim, "run"};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    std::string out, err;
    const int rc = run(argv, "run-bad", &out, &err, 60000);
    std::string joined;
    for (const auto& a : c.args) joined += a + " ";
    EXPECT_EQ(rc, c.rc) << joined << ": " << err;
    EXPECT_NE((err + out).find(c.says), std::string::npos) << joined << ": " << err << out;
  }
}

}  // namespace
}  // namespace muitare::testing
