// End-to-end oracle-mode exploration on synthetic worlds: a kinematic agent follows the planner's paths and
// scans by ray casting; ground-truth coverage of the walls' faces is measured independently of the planner.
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
  const RunResult r = run_exploration(w, o);
  std::printf("agents %zu %s: coverage %.3f complete %d time %.1f s t90 %.1f s plans %d crossings %d\n",
              o.starts.size(), to_string(mode), r.coverage, r.complete, r.time_s, r.time_to_90_s, r.plans,
              r.wall_crossings);
  return r;
}

TEST(Exploration, OneAgentExploresRooms) {
  const SyntheticWorld w = SyntheticWorld::rooms(40, 30, 3, 2);
  const RunResult r = run(w, {{3, 3, 0}}, PlanMode::kCooperative);
  EXPECT_TRUE(r.complete);
  EXPECT_GE(r.coverage, 0.95);
  EXPECT_EQ(r.wall_crossings, 0);
}

}  // namespace
}  // namespace muitare::explore::test
