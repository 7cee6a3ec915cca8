// Real-time pacing against a fake clock: steps are due on the grid, never early; a late loop catches
// up back to back; beyond the lag limit the debt is dropped (counted); the window factor says how fast
// it really ran.
#include <gtest/gtest.h>

#include "sim/hil/realtime_pacer.hpp"

namespace muitare::sim::hil {
namespace {

TEST(RealtimePacer, StepsAreDueOnTheGrid) {
  RealtimePacer p(10'000, 1'000'000);
  EXPECT_EQ(p.after_step(1'002'000), 1'010'000u);  // a fast step waits for its slot
  EXPECT_EQ(p.after_step(1'010'500), 1'020'000u);
  EXPECT_EQ(p.lag_resets(), 0u);
}

TEST(RealtimePacer, CatchesUpAfterASlowStepWithoutDrift) {
  RealtimePacer p(10'000, 0);
  EXPECT_EQ(p.after_step(45'000), 10'000u);  // 35 ms late: the next steps are due at once
  EXPECT_EQ(p.after_step(46'000), 20'000u);
  EXPECT_EQ(p.after_step(47'000), 30'000u);
  EXPECT_EQ(p.after_step(48'000), 40'000u);
  EXPECT_EQ(p.after_step(49'000), 50'000u);  // caught up: back on the original grid
  EXPECT_EQ(p.lag_resets(), 0u);
}

TEST(RealtimePacer, DropsADebtBeyondTheLagLimit) {
  RealtimePacer p(10'000, 0, 250'000);
  EXPECT_EQ(p.after_step(400'000), 400'000u);  // 390 ms behind: re-anchored at now
  EXPECT_EQ(p.lag_resets(), 1u);
  EXPECT_EQ(p.after_step(401'000), 410'000u);
}

TEST(RealtimePacer, WindowFactorMeasuresTheAchievedSpeed) {
  RealtimePacer p(10'000, 0, 250'000, 1'000'000);
  // Each step takes 20 ms of wall time: half real time.
  TimeUs now = 0;
  std::optional<double> f;
  for (int i = 0; i < 60 && !f; ++i) {
    now += 20'000;
    p.after_step(now);
    f = p.take_window_factor();
  }
  ASSERT_TRUE(f.has_value());
  EXPECT_NEAR(*f, 0.5, 1e-9);
  EXPECT_FALSE(p.take_window_factor().has_value()) << "once per window";
  EXPECT_NEAR(p.total_factor(now), 0.5, 1e-9);
}

}  // namespace
}  // namespace muitare::sim::hil
