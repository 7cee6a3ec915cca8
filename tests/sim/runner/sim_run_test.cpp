// End-to-end: simulator + firmware cores + server over the in-process CAN bus, small world, fixed seeds.
#include "sim/runner/sim_run.hpp"
#include "tests/sim/runner/run_dir.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace muitare::sim {
namespace {

std::string out_dir(const std::string& name) { return fresh_run_dir("muitare-run", name); }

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

// Merges are judged where the maps overlap (each robot's odometry drift absorbed, server/report/
// merge_error.hpp) and, as before, against the true start poses: both in the report. campus-patch,
// 3 agents, seed 5 merges agents 3 and 1 at 33 s (measured).
TEST(SimRun, MergesAreJudgedAtTheOverlapAndAtTheStart) {
  RunOptions o = small_run("judged", server::Strategy::kMuiTare, 3, 40);
  o.scenario.world = "campus-patch";
  o.scenario.seed = 5;
  const RunOutcome out = run_simulation(o);
  for (const auto& p : out.problems) ADD_FAILURE() << p;
  ASSERT_GE(out.report.merges.size(), 1u) << "the scenario no longer merges by 40 s: pick another";
  for (const auto& m : out.report.merges) {
    EXPECT_EQ(m.judged, "overlap");
    ASSERT_TRUE(m.trans_err_m && m.rot_err_deg && m.trans_err_start_m && m.rot_err_start_deg);
    EXPECT_LT(*m.trans_err_m, 0.5);
    EXPECT_LT(*m.rot_err_deg, 2.0);
    EXPECT_FALSE(m.wrong);
  }
  EXPECT_EQ(out.report.wrong_merges, 0);
  std::ifstream in(out.dir + "/summary.json");
  const auto j = nlohmann::json::parse(in);
  for (const auto& m : j["merges"]) {
    EXPECT_EQ(m["judged"], "overlap");
    EXPECT_TRUE(m["trans_err_start_m"].is_number());
    EXPECT_TRUE(m["rot_err_start_deg"].is_number());
  }
  // What became of the candidates: every one is merged, open or rejected for a named reason.
  const auto& cands = j["extra"]["merge_candidates"];
  uint64_t rejected = 0;
  for (const auto& [reason, n] : cands["rejected"].items()) {
    EXPECT_NE(reason, "none");
    rejected += n.get<uint64_t>();
  }
  EXPECT_EQ(cands["merged"].get<uint64_t>(), out.report.merges.size());
  EXPECT_EQ(cands["detected"].get<uint64_t>(), cands["merged"].get<uint64_t>() + cands["open"].get<uint64_t>() + rejected);
  EXPECT_EQ(out.merge_candidates.detected, cands["detected"].get<uint64_t>());
}

// Faults on the bus and a firmware reboot: the run goes on, what was injected is counted.
TEST(SimRun, SurvivesFrameLossAndAReboot) {
  RunOptions o = small_run("faults", server::Strategy::kMuiTare, 2, 40);
  o.faults.loss_probability = 0.1;
  // Early: under 10 % loss most keyframes arrive partial (a chunk is 16 frames, no re-send), and on that
  // thin map the explorer may declare completion at about 4 s (known, docs/faults.md); the reboot at
  // 3 s is what this test is about.
  o.reboots.push_back({1, 3.0});
  const RunOutcome out = run_simulation(o);
  for (const auto& p : out.problems) ADD_FAILURE() << p;
  const auto& r = out.report;
  EXPECT_GT(r.sim_time_s, 3.0);
  EXPECT_GT(r.extra["faults_injected"]["lost"].get<uint64_t>(), 30u);
  EXPECT_EQ(r.firmware[1]["session"], 2);
  ASSERT_TRUE(r.explored_volume_m3 && r.explorable_volume_m3);
  EXPECT_GT(*r.explored_volume_m3, 0.3 * *r.explorable_volume_m3);
  for (const auto& f : r.firmware) EXPECT_EQ(f["paths_rejected_malformed"], 0);
}

}  // namespace
}  // namespace muitare::sim

#include "shared/bus/text/frame_text.hpp"

namespace muitare::sim {
namespace {

// A scheduled bus-off period: counted in the report, nothing is on the bus while it lasts, and the
// CAN traffic is kept as a candump log that parses line by line (and that can-utils' log2asc reads).
TEST(SimRun, BusOffIsCountedAndTheCandumpLogIsSilentDuringIt) {
  RunOptions o = small_run("busoff", server::Strategy::kMuiTare, 2, 12);
  o.bus_offs.push_back({5.0, 2.0});
  o.write_candump = true;
  const RunOutcome out = run_simulation(o);
  for (const auto& p : out.problems) ADD_FAILURE() << p;
  const auto& f = out.report.extra["faults_injected"];
  EXPECT_EQ(f["bus_off_scheduled"], 1);
  EXPECT_EQ(f["bus_off_periods"], 1);
  EXPECT_GT(f["bus_off_refused"].get<uint64_t>(), 0u) << "sends during bus-off fail";
  EXPECT_GT(out.report.extra["fault_response"]["firmware_tx_failures"].get<uint64_t>(), 0u);
  const std::string log = out.dir + "/can.log";
  std::ifstream in(log);
  ASSERT_TRUE(in) << log;
  std::string line;
  uint64_t lines = 0, before = 0, during = 0, after = 0;
  TimeUs last = 0;
  while (std::getline(in, line)) {
    TimeUs t = 0;
    char iface[16];
    can::Frame frame{};
    bus::ErrorText err;
    ASSERT_EQ(bus::parse_log_line(line, t, iface, sizeof(iface), frame, &err), Status::kOk) << line << ": " << err.c_str();
    EXPECT_STREQ(iface, "simcan0");
    EXPECT_GE(t, last) << "time runs forward";
    last = t;
    const double s = static_cast<double>(t) * 1e-6 - 1e9;  // simulated time 0 is written as 1e9 s
    (s < 5.0 ? before : s < 7.0 ? during : after)++;
    ++lines;
  }
  EXPECT_EQ(lines, out.report.extra["candump"]["frames"].get<uint64_t>());
  EXPECT_GT(before, 100u);
  EXPECT_EQ(during, 0u) << "no frame is on the bus while it is off";
  EXPECT_GT(after, 100u) << "traffic resumes";
  if (::access("/usr/bin/log2asc", X_OK) == 0) {
    const std::string cmd = "/usr/bin/log2asc -I '" + log + "' simcan0 > '" + log + ".asc'";
    EXPECT_EQ(std::system(cmd.c_str()), 0);
    std::ifstream asc(log + ".asc");
    std::string first;
    std::getline(asc, first);
    EXPECT_EQ(first.rfind("date ", 0), 0u) << first;
  }
}

TEST(SimRun, BadFaultsAndAnUnwritableCandumpAreRefused) {
  RunOptions o = small_run("badfaults", server::Strategy::kMuiTare, 2, 5);
  o.bus_offs.push_back({5.0, 0.0});
  EXPECT_THROW({ SimRun run(o); }, std::invalid_argument);
  o.bus_offs = {{-1.0, 2.0}};
  EXPECT_THROW({ SimRun run(o); }, std::invalid_argument);
  o.bus_offs.clear();
  o.candump_path = "/proc/no-such-dir/can.log";
  EXPECT_THROW({ SimRun run(o); }, std::invalid_argument);
}

}  // namespace
}  // namespace muitare::sim
