// LoopTiming (server/cli/loop_timing.hpp): the figures muitare-server reports on keeping up with real time.
#include "server/cli/loop_timing.hpp"

#include <gtest/gtest.h>

namespace muitare::server::cli {
namespace {

TEST(LoopTiming, EmptyRunHasNoSteps) {
  const LoopTimingSummary s = LoopTiming{}.summary(10.0);
  EXPECT_EQ(s.steps, 0u);
  EXPECT_EQ(s.step_wall_ms_max, 0.0);
  EXPECT_EQ(s.busy_share, 0.0);
}

// 1000 steps of 0.1 ms every 1 ms, one slow step of 300 ms wall with 100 ms CPU (preempted 200 ms),
// which also makes a gap of 301 ms before the next step.
TEST(LoopTiming, SlowStepsGapsAndPreemptionAreCounted) {
  LoopTiming lt;
  double t = 0;
  for (int k = 0; k < 1000; ++k) {
    if (k == 500) {
      lt.record(t, 300.0, 100.0);
      t += 0.301;
      continue;
    }
    lt.record(t, 0.1, 0.1);
    t += 0.001;
  }
  const LoopTimingSummary s = lt.summary(t);
  EXPECT_EQ(s.steps, 1000u);
  EXPECT_FLOAT_EQ(s.step_wall_ms_p50, 0.1f);
  EXPECT_FLOAT_EQ(s.step_wall_ms_p99, 0.1f);
  EXPECT_EQ(s.step_wall_ms_max, 300.0);
  EXPECT_EQ(s.step_cpu_ms_max, 100.0);
  EXPECT_EQ(s.steps_over_100ms, 1u);
  EXPECT_EQ(s.steps_over_1s, 0u);
  EXPECT_NEAR(s.preempted_s, 0.2, 1e-9);
  EXPECT_NEAR(s.gap_ms_max, 301.0, 1e-6);
  EXPECT_EQ(s.gaps_over_100ms, 1u);
  EXPECT_NEAR(s.slowest_step_at_s, 0.5, 1e-9);
  EXPECT_NEAR(s.busy_share, (999 * 0.1 + 300.0) * 1e-3 / t, 1e-9);
  const auto j = to_json(s);
  EXPECT_EQ(j.at("steps_over_100ms").get<uint64_t>(), 1u);
  EXPECT_EQ(j.at("gap_ms_max").get<double>(), s.gap_ms_max);
}

// A clock that goes backwards between steps (it should not: monotonic) gives no negative preemption or gap.
TEST(LoopTiming, CpuAboveWallIsNotNegativePreemption) {
  LoopTiming lt;
  lt.record(1.0, 1.0, 2.0);
  lt.record(0.5, 1.0, 1.0);
  const LoopTimingSummary s = lt.summary(1.0);
  EXPECT_EQ(s.preempted_s, 0.0);
  EXPECT_EQ(s.gap_ms_max, 0.0);
}

}  // namespace
}  // namespace muitare::server::cli
