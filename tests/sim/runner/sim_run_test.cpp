// End-to-end: simulator + firmware cores + server over the in-process CAN bus, small world, fixed seeds.
#include "sim/runner/sim_run.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace muitare::sim {
namespace {

std::string out_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("muitare-run-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir.string();
}

RunOptions small_run(const std::string& name, server::Strategy strategy, int agents, double cap_s) {
  RunOptions o;
  o.scenario.world = "rooms";
  o.scenario.robots = agents;
  o.scenario.seed = 3;
  o.strategy = strategy;
  o.time_cap_s = cap_s;
  o.out_dir = out_dir(name);
  o.name = "run";
  o.progress = false;
  return o;
}

TEST(SimRun, OracleMergeExploresAndWritesTheReport) {
  RunOptions o = small_run("oracle", server::Strategy::kMuiTare, 2, 120);
  o.oracle_merge = true;
  const RunOutcome out = run_simulation(o);
  for (const auto& p : out.problems) ADD_FAILURE() << p;
  const auto& r = out.report;
  ASSERT_TRUE(r.explored_volume_m3 && r.explorable_volume_m3);
  EXPECT_GT(*r.explored_volume_m3, 0.5 * *r.explorable_volume_m3) << r.end_reason;
  EXPECT_GT(r.plan_local_ms.count, 10u);
  for (double kbps : r.bandwidth_kBps_per_agent) {
    EXPECT_GT(kbps, 0.1);
    EXPECT_LT(kbps, 100.0);
  }
  for (const char* f : {"summary.json", "timeline.csv", "explored_volume.png", "trajectories.png", "map.ply", "map.pcd"})
    EXPECT_TRUE(std::filesystem::exists(out.dir + "/" + f)) << f;
  std::ifstream in(out.dir + "/summary.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["agents"], 2);
  EXPECT_EQ(j["world"], "rooms");
  EXPECT_TRUE(j["plan_local_ms"].contains("p99"));
}

TEST(SimRun, SameSeedSameRun) {
  auto run_once = [](const std::string& name) {
    RunOptions o = small_run(name, server::Strategy::kMuiTare, 2, 20);
    o.oracle_merge = true;
    SimRun run(o);
    while (!run.finished()) run.step();
    return std::make_pair(run.explored_m3(), run.sim_time_s());
  };
  const auto a = run_once("det-a");
  const auto b = run_once("det-b");
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
}

TEST(SimRun, BadOptionsAreRefusedWithAReason) {
  RunOptions o = small_run("bad", server::Strategy::kMuiTare, 0, 10);
  EXPECT_THROW({ SimRun run(o); }, std::exception);
  o.scenario.robots = 40;
  EXPECT_THROW({ SimRun run(o); }, std::exception);
  o.scenario.robots = 2;
  o.time_cap_s = -1;
  EXPECT_THROW({ SimRun run(o); }, std::exception);
}

}  // namespace
}  // namespace muitare::sim

namespace muitare::sim {
namespace {

// Every strategy runs end to end on the small world: the robots explore, the report parses.
class EveryStrategy : public ::testing::TestWithParam<server::Strategy> {};

TEST_P(EveryStrategy, ExploresAndReports) {
  const std::string name = server::to_string(GetParam());
  RunOptions o = small_run("strategy-" + name, GetParam(), 2, 40);
  const RunOutcome out = run_simulation(o);
  for (const auto& p : out.problems) ADD_FAILURE() << p;
  ASSERT_TRUE(out.report.explored_volume_m3 && out.report.explorable_volume_m3);
  EXPECT_GT(*out.report.explored_volume_m3, 0.3 * *out.report.explorable_volume_m3) << out.report.end_reason;
  EXPECT_GT(out.report.plan_local_ms.count, 0u);
  std::ifstream in(out.dir + "/summary.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["strategy"], name);
  EXPECT_EQ(j["merges"].size(), out.report.merges.size());
  for (const auto& f : j["firmware"]) EXPECT_GT(f["keyframes_sent"].get<int>(), 0);
}

INSTANTIATE_TEST_SUITE_P(Strategies, EveryStrategy,
                         ::testing::Values(server::Strategy::kMuiTare, server::Strategy::kMtare, server::Strategy::kTrust,
                                           server::Strategy::kSmmr, server::Strategy::kTare),
                         [](const auto& info) {
                           std::string n = server::to_string(info.param);
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

// Faults on the bus and a firmware reboot: the run goes on, what was injected is counted.
TEST(SimRun, SurvivesFrameLossAndAReboot) {
  RunOptions o = small_run("faults", server::Strategy::kMuiTare, 2, 40);
  o.faults.loss_probability = 0.1;
  o.reboots.push_back({1, 4.0});  // early: the small world may be explored within 10 s
  const RunOutcome out = run_simulation(o);
  for (const auto& p : out.problems) ADD_FAILURE() << p;
  const auto& r = out.report;
  EXPECT_GT(r.sim_time_s, 4.0);
  EXPECT_GT(r.extra["faults_injected"]["lost"].get<uint64_t>(), 50u);
  EXPECT_EQ(r.firmware[1]["session"], 2);
  ASSERT_TRUE(r.explored_volume_m3 && r.explorable_volume_m3);
  EXPECT_GT(*r.explored_volume_m3, 0.3 * *r.explorable_volume_m3);
  for (const auto& f : r.firmware) EXPECT_EQ(f["paths_rejected_malformed"], 0);
}

}  // namespace
}  // namespace muitare::sim
