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

class OracleExploration : public ::testing::TestWithParam<std::tuple<const char*, int>> {};

TEST_P(OracleExploration, CompletesWithNinetyFivePercentExplored) {
  const auto [world, agents] = GetParam();
  RunOptions o;
  o.scenario.world = world;
  o.scenario.robots = agents;
  o.scenario.seed = 1;
  o.strategy = server::Strategy::kMuiTare;
  o.oracle_merge = true;
  o.time_cap_s = 400;
  o.out_dir = (std::filesystem::temp_directory_path() /
               ("muitare-explore-oracle-" + std::string(world) + "-" + std::to_string(agents) + "-" +
                std::to_string(::getpid())))
                  .string();
  o.name = "run";
  o.progress = false;
  o.write_map = false;
  const RunOutcome out = run_simulation(o);
  const auto& r = out.report;
  ASSERT_TRUE(r.explored_volume_m3 && r.explorable_volume_m3);
  const double share = *r.explored_volume_m3 / *r.explorable_volume_m3;
  std::printf("%s, %d agents: %s after %.0f s, %.1f %% explored\n", world, agents, r.end_reason.c_str(), r.sim_time_s,
              100 * share);
  EXPECT_EQ(r.end_reason, "complete");
  EXPECT_GE(share, 0.95);
  std::filesystem::remove_all(o.out_dir);
}

INSTANTIATE_TEST_SUITE_P(SmallWorlds, OracleExploration,
                         ::testing::Combine(::testing::Values("rooms", "loop"), ::testing::Values(1, 2, 3)));

}  // namespace
}  // namespace muitare::sim
