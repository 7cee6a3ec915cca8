// `muitare-sim run` as a user calls it with bad input: each is a usage error naming the flag (exit 2)
// or, for an output folder that cannot be written, an error with the reason (exit 1); nothing hangs.
#include <gtest/gtest.h>
#include <unistd.h>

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
      {{"rooms", "--completion-rule", "never"}, 2, "completion-rule"},
      {{"rooms", "--safety", "maybe"}, 2, "--safety"},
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

// The opt-in completion rule reaches the server: the report names it.
TEST(RunCommand, CompletionRuleIsPassedToTheRunAndReported) {
  const std::string sim = tool("muitare-sim");
  const std::string out_dir = "/tmp/muitare-test-" + std::to_string(::getpid()) + "-completion-rule";
  for (const std::string rule : {"cells", "targets"}) {
    std::string out, err;
    const int rc = run({sim, "run", "rooms", "--agents", "1", "--time-cap", "2", "--progress", "off", "--out", out_dir,
                        "--name", rule, "--completion-rule", rule},
                       "run-completion-rule", &out, &err, 120000);
    ASSERT_EQ(rc, 0) << err;
    const std::string summary = read_file(out_dir + "/" + rule + "/summary.json");
    EXPECT_NE(summary.find("\"completion_rule\": \"" + rule + "\""), std::string::npos) << rule;
  }
}

// The firmware safety layer is on unless --safety off says otherwise (on by default since session 10,
// docs/firmware.md): the report says which.
TEST(RunCommand, SafetyLayerIsOnByDefaultAndOffOnRequest) {
  const std::string sim = tool("muitare-sim");
  const std::string out_dir = "/tmp/muitare-test-" + std::to_string(::getpid()) + "-safety";
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"default", {}}, {"on", {"--safety", "on"}}, {"off", {"--safety", "off"}}};
  for (const auto& [name, flag] : cases) {
    std::vector<std::string> argv = {sim, "run", "rooms", "--agents", "1", "--time-cap", "2", "--progress", "off",
                                     "--out", out_dir, "--name", name};
    argv.insert(argv.end(), flag.begin(), flag.end());
    std::string out, err;
    ASSERT_EQ(run(argv, "run-safety", &out, &err, 120000), 0) << err;
    const std::string summary = read_file(out_dir + "/" + name + "/summary.json");
    const bool on = name != "off";
    EXPECT_NE(summary.find(std::string("\"firmware_safety\": ") + (on ? "true" : "false")), std::string::npos)
        << name << ": " << summary.substr(0, 200);
  }
}

// The keyframe transport: ISO-TP chunks by default (the stream is opt-in, docs/protocol.md), the stream on
// request on CAN FD, refused on classic CAN (64-byte stream frames cannot go there); the report names
// the transport the agents used.
TEST(RunCommand, KeyframeTransportIsIsoTpUnlessTheStreamIsAskedForOnCanFd) {
  const std::string sim = tool("muitare-sim");
  const std::string out_dir = "/tmp/muitare-test-" + std::to_string(::getpid()) + "-transport";
  struct Case {
    std::string name;
    std::vector<std::string> flags;
    std::string reported;
  };
  const std::vector<Case> cases = {{"fd-default", {}, "isotp"},
                                   {"fd-stream", {"--keyframe-transport", "stream"}, "stream"},
                                   {"classic-default", {"--can", "classic"}, "isotp"}};
  for (const auto& c : cases) {
    std::vector<std::string> argv = {sim, "run", "rooms", "--agents", "1", "--time-cap", "2", "--progress", "off",
                                     "--out", out_dir, "--name", c.name};
    argv.insert(argv.end(), c.flags.begin(), c.flags.end());
    std::string out, err;
    ASSERT_EQ(run(argv, "run-transport", &out, &err, 120000), 0) << c.name << ": " << err;
    const std::string summary = read_file(out_dir + "/" + c.name + "/summary.json");
    EXPECT_NE(summary.find("\"keyframe_transport\": \"" + c.reported + "\""), std::string::npos) << c.name;
  }
  std::string out, err;
  EXPECT_EQ(run({sim, "run", "rooms", "--can", "classic", "--keyframe-transport", "stream", "--progress", "off", "--out", out_dir},
                "run-transport", &out, &err, 60000),
            2);
  EXPECT_NE(err.find("--keyframe-transport"), std::string::npos) << err;
}

}  // namespace
}  // namespace muitare::testing
