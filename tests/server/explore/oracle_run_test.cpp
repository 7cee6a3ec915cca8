// End to end, the planner's acceptance figure (issue 6): with the simulator's true transforms (oracle
// merge), 1, 2 and 3 agents explore a small world to completion and the ground truth says at least 95 %
// of its explorable volume was seen. Completion must be honest: declared complete with space unseen fails.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <tuple>

#include "sim/runner/sim_run.hpp"

namespace muitare::sim {
namespace {

struct OracleRun {
  std::string end_reason;
  double share = 0;
  double exploration_time_s = -1;  // -1: never complete
};

OracleRun run(const char* world, int agents, server::Strategy strategy) {
  RunOptions o;
  o.scenario.world = world;
  o.scenario.robots = agents;
  o.scenario.seed = 1;
  o.strategy = strategy;
  o.oracle_merge = true;
  o.time_cap_s = 400;
  o.out_dir = (std::filesystem::temp_directory_path() /
               ("muitare-explore-oracle-" + std::string(world) + "-" + std::to_string(agents) + "-" +
                server::to_string(strategy) + "-" + std::to_string(::getpid())))
                  .string();
  o.name = "run";
  o.progress = false;
  o.write_map = false;
  const RunOutcome out = run_simulation(o);
  const auto& r = out.report;
  OracleRun res;
  res.end_reason = r.end_reason;
  if (r.explored_volume_m3 && r.explorable_volume_m3) res.share = *r.explored_volume_m3 / *r.explorable_volume_m3;
  if (r.exploration_time_s) res.exploration_time_s = *r.exploration_time_s;
  std::printf("%s, %d agents, %s: %s after %.0f s, complete at %.0f s, %.1f %% explored\n", world, agents,
              server::to_string(strategy), r.end_reason.c_str(), r.sim_time_s, res.exploration_time_s,
              100 * res.share);
  std::filesystem::remove_all(o.out_dir);
  return res;
}

class OracleExploration
    : public ::testing::TestWithParam<std::tuple<const char*, int, server::Strategy>> {};

// Completion must be honest for every planning mode: complete means >= 95 % of the volume seen.
TEST_P(OracleExploration, CompletesWithNinetyFivePercentExplored) {
  const auto [world, agents, strategy] = GetParam();
  const OracleRun r = run(world, agents, strategy);
  // "complete", or "complete (agents still returning)" when a return home outlasts the runner's linger.
  EXPECT_EQ(r.end_reason.rfind("complete", 0), 0u) << r.end_reason;
  EXPECT_GT(r.exploration_time_s, 0);
  EXPECT_GE(r.share, 0.95);
}

INSTANTIATE_TEST_SUITE_P(SmallWorlds, OracleExploration,
                         ::testing::Combine(::testing::Values("rooms", "loop"), ::testing::Values(1, 2, 3),
                                            ::testing::Values(server::Strategy::kMuiTare,
                                                              server::Strategy::kMtare)));

// Issue 6: with 2-3 agents the cooperative planner (min-max routing) needs less time than mTARE (each agent
// routing alone). Oracle transforms, so the planners alone make the difference.
class CooperativeVsIndependent : public ::testing::TestWithParam<std::tuple<const char*, int>> {};

TEST_P(CooperativeVsIndependent, MuiTareCompletesSoonerThanMtare) {
  const auto [world, agents] = GetParam();
  const OracleRun coop = run(world, agents, server::Strategy::kMuiTare);
  const OracleRun indep = run(world, agents, server::Strategy::kMtare);
  ASSERT_GT(coop.exploration_time_s, 0) << "mui-tare did not complete";
  ASSERT_GT(indep.exploration_time_s, 0) << "mtare did not complete";
  EXPECT_LT(coop.exploration_time_s, indep.exploration_time_s);
}

INSTANTIATE_TEST_SUITE_P(SmallWorlds, CooperativeVsIndependent,
                         ::testing::Combine(::testing::Values("rooms", "loop"), ::testing::Values(2, 3)));

}  // namespace
}  // namespace muitare::sim
