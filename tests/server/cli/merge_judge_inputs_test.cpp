// The server process's merge judge inputs: OdometryPose reports sampled as they change, keyframes
// stamped on arrival, then, with the simulator's truth read at the end, each keyframe's drift frame W.
// A robot shoved 1.6 m at 8 s (its odometry does not see it): a merge aligning the maps as observed is
// right at the overlap, wrong against the start poses; a quarter-turn alias is wrong.
#include <gtest/gtest.h>

#include <cmath>

#include "server/cli/process_report.hpp"

namespace muitare::server::cli {
namespace {

Eigen::Isometry3d yaw_pose(double x, double y, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, 0);
  return T;
}

double yaw_of(const Eigen::Isometry3d& T) { return std::atan2(T.linear()(1, 0), T.linear()(0, 0)); }

protocol::Heartbeat heartbeat(uint16_t session) {
  protocol::Heartbeat hb;
  hb.session = session;
  return hb;
}

struct ShovedRun {
  const double t0 = 1.8e9;
  const Eigen::Isometry3d T_W_A1 = yaw_pose(0, 0, 0), T_W_A2 = yaw_pose(2, 6, 0.7);
  const Eigen::Isometry3d shove = yaw_pose(0, 1.6, 0);  // W_2 after the shove = T_W_A2 * shove
  AgentRegistry registry{5.0};
  KeyframeStore store;
  MergeJudgeInputs inputs;
  GroundTruth truth;

  ShovedRun() {
    registry.on_heartbeat(1, heartbeat(1), 0);
    registry.on_heartbeat(2, heartbeat(1), 0);
    uint32_t id = 0;
    // 60 s at a 10 ms loop: the truth at 5 Hz, OdometryPose at 10 Hz, a keyframe each 2 s per robot,
    // both driving along y = 0 of the world at 0.5 m/s.
    for (int k = 0; k <= 6000; ++k) {
      const double t = k * 0.01;
      const Eigen::Isometry3d G = yaw_pose(0.5 * t, 0, 0.2 * std::sin(t));  // turning a little
      const Eigen::Isometry3d W2 = t >= 8.0 ? T_W_A2 * shove : T_W_A2;
      if (k % 20 == 0)
        for (int node : {1, 2}) truth.trajectories[node].push_back({t0 + t, 0.5 * t, 0, 0, 0.2 * std::sin(t)});
      if (k % 10 == 0) {
        for (AgentId a : {1, 2}) {
          const Eigen::Isometry3d O = (a == 1 ? T_W_A1 : W2).inverse() * G;
          protocol::OdometryPose p;
          p.x = static_cast<float>(O.translation().x());
          p.y = static_cast<float>(O.translation().y());
          p.yaw = static_cast<float>(yaw_of(O));
          registry.on_pose(a, p, t);
        }
      }
      if (k % 200 == 0) {
        ++id;
        for (AgentId a : {1, 2}) {
          Keyframe kf;
          kf.agent = a;
          kf.id = id;
          kf.session = 1;
          kf.stamp_s = t;
          kf.T_A_S = (a == 1 ? T_W_A1 : W2).inverse() * G;
          kf.points_S = {Eigen::Vector3f(1, 0, 0)};
          EXPECT_EQ(store.add(kf).verdict, KeyframeVerdict::kAccepted);
        }
      }
      inputs.sample_odometry(registry, t0 + t);
      if (k % 10 == 5) inputs.stamp_keyframes(store, t0 + t);
    }
  }
  Eigen::Isometry3d T_observed() const { return T_W_A1.inverse() * T_W_A2 * shove; }
};

TEST(MergeJudgeInputs, AShovedMapMergedAsObservedIsRightAtTheOverlap) {
  const ShovedRun run;
  const auto ka = run.inputs.keyframes(run.store, run.truth, {1, 1}, run.t0 + 60);
  const auto kb = run.inputs.keyframes(run.store, run.truth, {2, 1}, run.t0 + 60);
  ASSERT_EQ(ka.size(), 30u);  // the one at 60 s was not stamped yet (arrivals are stamped at the watch period)
  ASSERT_EQ(kb.size(), 30u);
  // After the shove (and away from it by more than the window) W_2 is the shoved frame, to a few cm.
  EXPECT_LT((kb[20].T_W_A.translation() - (run.T_W_A2 * run.shove).translation()).norm(), 0.05);
  EXPECT_LT((kb[1].T_W_A.translation() - run.T_W_A2.translation()).norm(), 0.05);
  const Eigen::Isometry3d T_est = run.T_observed() * yaw_pose(0.1, -0.1, 0.004);
  const MergeJudgement j = judge_merge(T_est, run.T_W_A1.inverse() * run.T_W_A2, ka, kb);
  ASSERT_TRUE(j.overlap && j.start);
  EXPECT_FALSE(j.overlap->error.wrong);
  EXPECT_LT(j.overlap->error.trans_err_m, 0.3);
  EXPECT_TRUE(j.start->wrong);
  const MergeJudgement alias = judge_merge(yaw_pose(14, -14, M_PI / 2) * T_est, std::nullopt, ka, kb);
  ASSERT_TRUE(alias.overlap.has_value());
  EXPECT_TRUE(alias.overlap->error.wrong);
}

TEST(MergeJudgeInputs, OnlyKeyframesArrivedByTheMergeAndCoveredByTheTruth) {
  ShovedRun run;
  EXPECT_EQ(run.inputs.keyframes(run.store, run.truth, {1, 1}, run.t0 + 10).size(), 5u);  // 0, 2, ..., 8 s (the 10 s one arrived at 10.05)
  EXPECT_TRUE(run.inputs.keyframes(run.store, run.truth, {3, 1}, run.t0 + 60).empty());  // unknown agent
  EXPECT_TRUE(run.inputs.keyframes(run.store, run.truth, {1, 2}, run.t0 + 60).empty());  // unknown session
  GroundTruth other_clock = run.truth;  // a truth of another run (times an hour later): nothing judged
  for (auto& [node, traj] : other_clock.trajectories)
    for (auto& p : traj) p.t_unix_s += 3600;
  EXPECT_TRUE(run.inputs.keyframes(run.store, other_clock, {1, 1}, run.t0 + 1e5).empty());
  GroundTruth none;
  EXPECT_TRUE(run.inputs.keyframes(run.store, none, {1, 1}, run.t0 + 60).empty());
}

}  // namespace
}  // namespace muitare::server::cli
