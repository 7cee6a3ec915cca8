// End-to-end oracle-mode exploration on synthetic worlds: kinematic agents follow the planner's paths and
// scan by ray casting; ground-truth coverage of the walls' faces is measured independently of the planner.
#include <gtest/gtest.h>

#include <cstdio>

#include "synthetic_world.hpp"

namespace muitare::explore::test {
namespace {

RunResult run(const SyntheticWorld& w, std::vector<Eigen::Vector3d> starts, PlanMode mode, double max_t = 600) {
  RunOptions o;
  o.starts = std::move(starts);
  o.mode = mode;
  o.max_time_s = max_t;
  // The routing solver stops on an iteration budget, not on the clock, so the run is the same on a slow
  // (sanitizer, loaded) machine as on a fast one.
  o.config.global_time_limit_ms = 60000;
  o.config.global_max_iterations = 100;
  const RunResult r = run_exploration(w, o);
  double dist = 0;
  for (double d : r.distance_m) dist += d;
  std::printf("agents %zu %s: coverage %.3f complete %d time %.1f s t90 %.1f s plans %d crossings %d dist %.0f m\n",
              o.starts.size(), to_string(mode), r.coverage, r.complete, r.time_s, r.time_to_90_s, r.plans,
              r.wall_crossings, dist);
  return r;
}

const std::vector<Eigen::Vector3d> kStarts{{3, 3, 0}, {5, 3, 0}, {3, 5, 0}};

TEST(Exploration, OneAgentExploresRooms) {
  const SyntheticWorld w = SyntheticWorld::rooms(40, 30, 3, 2);
  const RunResult r = run(w, {kStarts[0]}, PlanMode::kCooperative);
  EXPECT_TRUE(r.complete);
  EXPECT_GE(r.coverage, 0.95);
  EXPECT_EQ(r.wall_crossings, 0);
}

class MultiAgent : public ::testing::TestWithParam<int> {};

TEST_P(MultiAgent, CooperativeCoversAndBeatsIndependent) {
  const int n = GetParam();
  const SyntheticWorld w = SyntheticWorld::rooms(60, 40, 4, 3);
  const std::vector<Eigen::Vector3d> starts(kStarts.begin(), kStarts.begin() + n);
  const RunResult coop = run(w, starts, PlanMode::kCooperative);
  EXPECT_TRUE(coop.complete);
  EXPECT_GE(coop.coverage, 0.95);
  EXPECT_EQ(coop.wall_crossings, 0);
  if (n >= 2) {
    const RunResult indep = run(w, starts, PlanMode::kIndependent);
    EXPECT_GE(indep.coverage, 0.9);
    // Completion time and distance driven (redundant exploration). Not the time to 90 %: since independent
    // agents route every cell too (honest completion), the 2-agent independent run reaches 90 % first
    // (62.5 vs 70 s) and then spends 24 s more than the cooperative one to finish.
    EXPECT_LT(coop.time_s, indep.time_s);
    double coop_m = 0, indep_m = 0;
    for (double d : coop.distance_m) coop_m += d;
    for (double d : indep.distance_m) indep_m += d;
    EXPECT_LT(coop_m, indep_m);
  }
}

INSTANTIATE_TEST_SUITE_P(Agents, MultiAgent, ::testing::Values(1, 2, 3));

TEST(Exploration, TwoFloorsWithRamp) {
  const SyntheticWorld w = SyntheticWorld::two_floors();
  const RunResult r = run(w, {{3, 3, 0}}, PlanMode::kCooperative);
  EXPECT_TRUE(r.complete);
  EXPECT_GE(r.coverage, 0.95);
  EXPECT_EQ(r.wall_crossings, 0);
  EXPECT_GT(r.max_z, 3.0) << "the agent never went up the ramp";
}

}  // namespace
}  // namespace muitare::explore::test
