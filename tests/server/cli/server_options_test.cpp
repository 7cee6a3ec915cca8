// muitare-server's command line: defaults, every flag, and clear refusals of bad values.
#include <gtest/gtest.h>

#include <vector>

#include "server/cli/server_options.hpp"

namespace muitare::server::cli {
namespace {

ParseOutcome parse(std::vector<const char*> args) {
  args.insert(args.begin(), "muitare-server");
  return parse_server_options(static_cast<int>(args.size()), args.data());
}

TEST(ServerOptions, Defaults) {
  const auto r = parse({"--bus", "bus:demo"});
  ASSERT_TRUE(r.options) << r.error;
  EXPECT_EQ(r.options->bus, "bus:demo");
  EXPECT_EQ(r.options->strategy, Strategy::kMuiTare);
  EXPECT_EQ(r.options->duration_s, 0);
  EXPECT_TRUE(r.options->ground_truth.empty());
}

TEST(ServerOptions, EveryFlag) {
  const auto r = parse({"--bus", "socketcan:vcan0", "--strategy", "smmr", "--out", "/tmp/x", "--name", "run1",
                        "--duration-s", "12.5", "--ground-truth", "gt.json", "--progress", "off", "--wait-bus-s", "3",
                        "--can", "classic", "--bitrate", "500000", "--seed", "7", "--ground-truth-wait-s", "0.5"});
  ASSERT_TRUE(r.options) << r.error;
  const auto& o = *r.options;
  EXPECT_EQ(o.strategy, Strategy::kSmmr);
  EXPECT_EQ(o.out_dir, "/tmp/x");
  EXPECT_EQ(o.name, "run1");
  EXPECT_DOUBLE_EQ(o.duration_s, 12.5);
  EXPECT_EQ(o.ground_truth, "gt.json");
  EXPECT_EQ(o.progress, ServerProcessOptions::Progress::kOff);
  EXPECT_DOUBLE_EQ(o.wait_bus_s, 3);
  EXPECT_TRUE(o.classic_can);
  EXPECT_EQ(o.nominal_bps, 500000u);
  EXPECT_EQ(o.data_bps, 500000u);
  EXPECT_EQ(o.seed, 7u);
  EXPECT_DOUBLE_EQ(o.ground_truth_wait_s, 0.5);
  const auto fd = parse({"--bus", "bus:a", "--bitrate", "1000000:8000000"});
  ASSERT_TRUE(fd.options) << fd.error;
  EXPECT_EQ(fd.options->data_bps, 8000000u);
}

TEST(ServerOptions, RefusesBadInputWithTheFlagNamed) {
  const std::vector<std::pair<std::vector<const char*>, const char*>> bad = {
      {{}, "--bus is required"},
      {{"--bus", "mem:"}, "--bus"},
      {{"--bus", "bus:"}, "--bus"},
      {{"--bus", "tcp:1.2.3.4"}, "--bus"},
      {{"--bus", "bus:a", "--strategy", "random"}, "--strategy"},
      {{"--bus", "bus:a", "--duration-s", "-1"}, "--duration-s"},
      {{"--bus", "bus:a", "--duration-s", "nan"}, "--duration-s"},
      {{"--bus", "bus:a", "--duration-s", "5s"}, "--duration-s"},
      {{"--bus", "bus:a", "--name", "../up"}, "--name"},
      {{"--bus", "bus:a", "--progress", "sometimes"}, "--progress"},
      {{"--bus", "bus:a", "--can", "fast"}, "--can"},
      {{"--bus", "bus:a", "--bitrate", "5"}, "--bitrate"},
      {{"--bus", "bus:a", "--bitrate", "1000000:10"}, "--bitrate"},
      {{"--bus", "bus:a", "--seed", "1.5"}, "--seed"},
      {{"--bus", "bus:a", "--ground-truth-wait-s", "-2"}, "--ground-truth-wait-s"},
      {{"--bus", "bus:a", "--frobnicate", "1"}, "unknown option"},
      {{"--bus"}, "needs a value"},
  };
  for (const auto& [args, what] : bad) {
    const auto r = parse(args);
    EXPECT_FALSE(r.options);
    EXPECT_NE(r.error.find(what), std::string::npos) << r.error;
  }
}

TEST(ServerOptions, HelpIsNotAnError) {
  const auto r = parse({"--help"});
  EXPECT_FALSE(r.options);
  EXPECT_TRUE(r.error.empty());
  EXPECT_NE(std::string(server_usage()).find("--ground-truth"), std::string::npos);
}

}  // namespace
}  // namespace muitare::server::cli
