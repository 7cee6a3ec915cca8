// StuckDetector on constructed positions: still -> stuck after the configured time, told to stop ->
// done (never stuck), moving again -> moving with the stuck time kept, restart after a reboot.
#include "sim/runner/stuck_detector.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace muitare::sim {
namespace {

TEST(StuckDetector, AStillAgentIsStuckAfterTheConfiguredTime) {
  StuckDetector d(1, {30.0, 1.0});
  const Eigen::Vector3d p(5, 5, 0);
  for (int t = 0; t < 30; ++t) {
    d.update(0, t, p + Eigen::Vector3d(0.01 * t, 0, 0), false);  // creeping 0.3 m in 30 s: still
    EXPECT_EQ(d.state(0).state, AgentProgress::kMoving) << t;
  }
  d.update(0, 30, p, false);
  EXPECT_EQ(d.state(0).state, AgentProgress::kStuck);
  EXPECT_DOUBLE_EQ(d.state(0).stuck_since_s, 0);
  EXPECT_EQ(d.state(0).stuck_periods, 1);
  EXPECT_TRUE(d.any_stuck());
  EXPECT_TRUE(d.all_stuck_or_done());
}

TEST(StuckDetector, AMovingAgentIsNeverStuck) {
  StuckDetector d(1, {30.0, 1.0});
  for (int t = 0; t < 1000; ++t) d.update(0, t, Eigen::Vector3d(0.5 * t, 0, 0), false);  // 0.5 m/s
  EXPECT_EQ(d.state(0).state, AgentProgress::kMoving);
  EXPECT_EQ(d.state(0).stuck_periods, 0);
  EXPECT_FALSE(d.any_stuck());
  EXPECT_FALSE(d.all_stuck_or_done());
}

TEST(StuckDetector, AnAgentToldToStopIsDoneNotStuck) {
  StuckDetector d(2, {30.0, 1.0});
  for (int t = 0; t < 200; ++t) {
    d.update(0, t, Eigen::Vector3d(1, 1, 0), true);       // home, told to stop
    d.update(1, t, Eigen::Vector3d(0.5 * t, 0, 0), false);  // still exploring
  }
  EXPECT_EQ(d.state(0).state, AgentProgress::kDone);
  EXPECT_FALSE(d.any_stuck());
  EXPECT_FALSE(d.all_stuck_or_done()) << "agent 2 is still moving";
  // A done agent that is sent on again starts a fresh still period from then.
  for (int t = 200; t < 229; ++t) d.update(0, t, Eigen::Vector3d(1, 1, 0), false);
  EXPECT_EQ(d.state(0).state, AgentProgress::kMoving);
  d.update(0, 230, Eigen::Vector3d(1, 1, 0), false);
  EXPECT_EQ(d.state(0).state, AgentProgress::kStuck);
  EXPECT_DOUBLE_EQ(d.state(0).stuck_since_s, 199);
}

TEST(StuckDetector, MovingAgainLeavesTheStuckStateAndKeepsTheTime) {
  StuckDetector d(1, {10.0, 1.0});
  for (int t = 0; t <= 25; ++t) d.update(0, t, Eigen::Vector3d::Zero(), false);
  EXPECT_EQ(d.state(0).state, AgentProgress::kStuck);
  EXPECT_DOUBLE_EQ(d.state(0).stuck_total_s, 25);
  d.update(0, 26, Eigen::Vector3d(2, 0, 0), false);
  EXPECT_EQ(d.state(0).state, AgentProgress::kMoving);
  EXPECT_DOUBLE_EQ(d.state(0).stuck_since_s, -1);
  EXPECT_DOUBLE_EQ(d.state(0).stuck_total_s, 25);
  for (int t = 27; t <= 36; ++t) d.update(0, t, Eigen::Vector3d(2, 0, 0), false);
  EXPECT_EQ(d.state(0).state, AgentProgress::kStuck);
  EXPECT_EQ(d.state(0).stuck_periods, 2);
}

TEST(StuckDetector, ARestartBeginsAFreshStillPeriod) {
  StuckDetector d(1, {10.0, 1.0});
  for (int t = 0; t <= 12; ++t) d.update(0, t, Eigen::Vector3d::Zero(), false);
  ASSERT_EQ(d.state(0).state, AgentProgress::kStuck);
  d.restart(0, 12.5, Eigen::Vector3d::Zero());
  EXPECT_EQ(d.state(0).state, AgentProgress::kMoving);
  for (int t = 13; t < 22; ++t) d.update(0, t, Eigen::Vector3d::Zero(), false);
  EXPECT_EQ(d.state(0).state, AgentProgress::kMoving);
  d.update(0, 23, Eigen::Vector3d::Zero(), false);
  EXPECT_EQ(d.state(0).state, AgentProgress::kStuck);
}

TEST(StuckDetector, BadConfigurationIsRefused) {
  EXPECT_THROW(StuckDetector(1, {0.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(StuckDetector(1, {10.0, -1.0}), std::invalid_argument);
  EXPECT_THROW(StuckDetector(-1, {10.0, 1.0}), std::invalid_argument);
  StuckDetector none(0, {10.0, 1.0});
  EXPECT_FALSE(none.all_stuck_or_done()) << "no agents: nothing to end the run on";
}

}  // namespace
}  // namespace muitare::sim
