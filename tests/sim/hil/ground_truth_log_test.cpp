// The ground-truth file: the contract's fields, parsed back with a JSON reader; written atomically.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "sim/hil/ground_truth_log.hpp"

namespace muitare::sim::hil {
namespace {

TEST(GroundTruthLog, JsonHasTheContractsFields) {
  GroundTruthLog log("rooms", 7, 123.5, 2);
  log.set_start(0, PoseSample{0, 1, 2, 0.3, 0.5});
  log.set_start(1, PoseSample{0, -1, 2, 0.3, -0.5});
  log.add_volume({1765000000.0, 0.0});
  log.add_volume({1765000001.0, 12.5});
  log.add_pose(0, {1765000000.0, 1, 2, 0.3, 0.5});
  log.add_pose(0, {1765000000.2, 1.1, 2, 0.3, 0.5});
  log.add_pose(1, {1765000000.0, -1, 2, 0.3, -0.5});
  log.set_realtime_factor(0.99);
  const nlohmann::json j = nlohmann::json::parse(log.to_json());
  EXPECT_EQ(j.at("world"), "rooms");
  EXPECT_EQ(j.at("seed"), 7);
  EXPECT_DOUBLE_EQ(j.at("explorable_volume_m3").get<double>(), 123.5);
  EXPECT_EQ(j.at("clock"), "unix");
  EXPECT_DOUBLE_EQ(j.at("realtime_factor").get<double>(), 0.99);
  ASSERT_EQ(j.at("timeline").size(), 2u);
  EXPECT_DOUBLE_EQ(j["timeline"][1].at("t_unix_s").get<double>(), 1765000001.0);
  EXPECT_DOUBLE_EQ(j["timeline"][1].at("explored_m3").get<double>(), 12.5);
  ASSERT_EQ(j.at("robots").size(), 2u);
  EXPECT_EQ(j["robots"][0].at("node"), 1);
  EXPECT_EQ(j["robots"][1].at("node"), 2);
  EXPECT_DOUBLE_EQ(j["robots"][1].at("start").at("yaw").get<double>(), -0.5);
  const auto& tr = j["robots"][0].at("trajectory");
  ASSERT_EQ(tr.size(), 2u);
  for (const char* k : {"t_unix_s", "x", "y", "z", "yaw"}) EXPECT_TRUE(tr[1].contains(k)) << k;
  EXPECT_DOUBLE_EQ(tr[1]["x"].get<double>(), 1.1);
  // Full double precision survives (unix seconds need 16 digits for microseconds).
  EXPECT_DOUBLE_EQ(tr[1]["t_unix_s"].get<double>(), 1765000000.2);
}

TEST(GroundTruthLog, WritesAtomicallyAndReportsFailure) {
  GroundTruthLog log("loop", 1, 10, 1);
  const std::string path = "/tmp/muitare-gt-test-" + std::to_string(::getpid()) + ".json";
  std::string error;
  ASSERT_TRUE(log.write_file(path, &error)) << error;
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(nlohmann::json::parse(text.str()).at("world"), "loop");
  std::ifstream tmp(path + ".tmp");
  EXPECT_FALSE(tmp.good()) << "the temporary file is renamed away";
  std::remove(path.c_str());
  EXPECT_FALSE(log.write_file("/nonexistent-dir/x/gt.json", &error));
  EXPECT_NE(error.find("cannot write"), std::string::npos) << error;
}

}  // namespace
}  // namespace muitare::sim::hil
