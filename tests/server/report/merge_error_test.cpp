#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "server/report/merge_error.hpp"

namespace muitare::server {
namespace {

Eigen::Isometry3d pose(double x, double y, double yaw_deg) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, 0);
  T.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

MergeRecord record(int a, int b) {
  MergeRecord r;
  r.agents = {a, b};
  r.time_s = 12;
  return r;
}

TEST(MergeError, MeasuresTheResidualTransform) {
  const MergeError e = merge_error(pose(1, 2, 10), pose(1.3, 2.4, 12));
  EXPECT_NEAR(e.rot_err_deg, 2.0, 1e-9);
  EXPECT_FALSE(e.wrong);
  EXPECT_TRUE(merge_error(pose(0, 0, 0), pose(1.6, 0, 0)).wrong);  // beyond 1.5 m
  EXPECT_TRUE(merge_error(pose(0, 0, 0), pose(0, 0, 6)).wrong);    // beyond 5 degrees
}

TEST(AddMerge, FillsErrorsAndCountsWrongMergesOnlyWithTruth) {
  RunReport rep;
  add_merge(rep, record(1, 2), pose(0.1, 0, 0), pose(0, 0, 0));
  add_merge(rep, record(2, 3), pose(30, 0, 180), pose(0, 0, 0));
  add_merge(rep, record(1, 3), pose(5, 5, 0), std::nullopt);
  ASSERT_EQ(rep.merges.size(), 3u);
  EXPECT_NEAR(*rep.merges[0].trans_err_m, 0.1, 1e-9);
  EXPECT_FALSE(rep.merges[0].wrong);
  EXPECT_TRUE(rep.merges[1].wrong);
  EXPECT_FALSE(rep.merges[2].trans_err_m.has_value());  // no truth: unknown, not "right"
  EXPECT_FALSE(rep.merges[2].rot_err_deg.has_value());
  EXPECT_EQ(rep.wrong_merges, 1);
}

// A constructed shove (the session-5 CI case): robot b is pushed 1.6 m sideways at 8 s, its wheels do
// not see it, so from then on its map is 1.6 m off its start-pose frame. Robot a drives the same
// corridor without drift. Keyframes every metre along y = 0 in the world.
struct ShoveCase {
  Eigen::Isometry3d T_W_Aa = pose(3, -2, 30), T_W_Ab = pose(-4, 5, -70);
  Eigen::Isometry3d W_b_after = T_W_Ab * pose(0, 1.6, 0);  // the drift-absorbing frame after the shove
  std::vector<JudgedKeyframe> a, b;
  ShoveCase() {
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector3d p_W(i, 0, 0.4);
      a.push_back({T_W_Aa.inverse() * p_W, T_W_Aa});
      const bool shoved = i >= 4;  // its keyframes from 8 s on
      const Eigen::Isometry3d W_b = shoved ? W_b_after : T_W_Ab;
      b.push_back({W_b.inverse() * Eigen::Vector3d(i + 0.3, 0.2, 0.4), W_b});
    }
  }
  Eigen::Isometry3d true_start() const { return T_W_Aa.inverse() * T_W_Ab; }
  Eigen::Isometry3d true_overlap() const { return T_W_Aa.inverse() * W_b_after; }
};

TEST(MergeErrorAtOverlap, ACorrectMergeOfAShovedMapIsNotWrong) {
  const ShoveCase c;
  // The merge aligns the maps as observed (after the shove), 0.2 m / 1 degree off.
  const Eigen::Isometry3d T_est = c.true_overlap() * pose(0.2, 0, 1);
  const MergeJudgement j = judge_merge(T_est, c.true_start(), c.a, c.b);
  ASSERT_TRUE(j.overlap.has_value());
  ASSERT_TRUE(j.start.has_value());
  EXPECT_NEAR(j.overlap->error.trans_err_m, 0.2, 0.05);
  EXPECT_FALSE(j.overlap->error.wrong);
  EXPECT_GT(j.start->trans_err_m, 1.5);  // the old judgement calls it wrong
  EXPECT_TRUE(j.start->wrong);
  EXPECT_STREQ(j.judged(), "overlap");
  EXPECT_GE(j.overlap->pairs, 10);
  RunReport rep;
  add_merge(rep, record(1, 2), j);
  EXPECT_EQ(rep.wrong_merges, 0);
  EXPECT_FALSE(rep.merges[0].wrong);
  EXPECT_NEAR(*rep.merges[0].trans_err_m, 0.2, 0.05);
  EXPECT_GT(*rep.merges[0].trans_err_start_m, 1.5);
  EXPECT_EQ(rep.merges[0].judged, "overlap");
  const auto js = to_json(rep);
  EXPECT_EQ(js["merges"][0]["judged"], "overlap");
  EXPECT_TRUE(js["merges"][0]["trans_err_start_m"].is_number());
  EXPECT_TRUE(js["merges"][0]["rot_err_start_deg"].is_number());
}

TEST(MergeErrorAtOverlap, AQuarterTurnAliasIsStillWrong) {
  const ShoveCase c;
  // The estimate turns b's map a quarter about the corridor's middle (an identical square room).
  const Eigen::Vector3d mid_Aa = c.T_W_Aa.inverse() * Eigen::Vector3d(10, 0, 0.4);
  Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
  turn.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  turn.translation() = mid_Aa - turn.linear() * mid_Aa;
  const MergeJudgement j = judge_merge(turn * c.true_overlap(), c.true_start(), c.a, c.b);
  ASSERT_TRUE(j.overlap.has_value());
  EXPECT_TRUE(j.overlap->error.wrong);
  EXPECT_NEAR(j.overlap->error.rot_err_deg, 90, 1e-6);
  RunReport rep;
  add_merge(rep, record(1, 2), j);
  EXPECT_EQ(rep.wrong_merges, 1);
}

TEST(MergeErrorAtOverlap, AShiftedAliasIsWrongAndNoDriftMeansBothJudgementsAgree) {
  ShoveCase c;
  c.W_b_after = c.T_W_Ab;  // no shove
  for (auto& k : c.b) k.T_W_A = c.T_W_Ab;
  for (size_t i = 0; i < c.b.size(); ++i) c.b[i].p_A = c.T_W_Ab.inverse() * Eigen::Vector3d(i + 0.3, 0.2, 0.4);
  const Eigen::Isometry3d T_est = c.true_start() * pose(0.1, 0.1, 0.5);
  const MergeJudgement right = judge_merge(T_est, c.true_start(), c.a, c.b);
  ASSERT_TRUE(right.overlap && right.start);
  // Without drift the truths agree; the error is measured at the overlap's keyframe, not at A_b's origin.
  EXPECT_NEAR(right.overlap->error.rot_err_deg, right.start->rot_err_deg, 1e-9);
  EXPECT_LT(right.overlap->error.trans_err_m, 0.3);
  EXPECT_FALSE(right.overlap->error.wrong);
  // 8 m along the corridor (a repeated bay): the estimate still superimposes keyframes, all wrong.
  Eigen::Isometry3d along = Eigen::Isometry3d::Identity();
  along.translation() = c.T_W_Aa.linear().transpose() * Eigen::Vector3d(8, 0, 0);  // 8 m along, in A_a
  const MergeJudgement alias = judge_merge(along * c.true_start(), c.true_start(), c.a, c.b);
  ASSERT_TRUE(alias.overlap.has_value());
  EXPECT_TRUE(alias.overlap->error.wrong);
  EXPECT_NEAR(alias.overlap->error.trans_err_m, 8, 1e-6);
}

// A 2-degree yaw error about the overlap, 60 m from the start: at the start pose it is 2 m off (the
// start judgement calls it wrong), at the overlap, where the maps are joined, it is right.
TEST(MergeErrorAtOverlap, TranslationIsMeasuredAtTheOverlapNotAtTheOrigin) {
  const Eigen::Isometry3d T_W_A = pose(0, 0, 0);
  std::vector<JudgedKeyframe> a, b;
  for (int i = 0; i < 5; ++i) {
    a.push_back({Eigen::Vector3d(60 + i, 0, 0.4), T_W_A});
    b.push_back({Eigen::Vector3d(60 + i, 0.1, 0.4), T_W_A});
  }
  Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();  // 2 degrees about (62, 0)
  turn.linear() = Eigen::AngleAxisd(2 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  turn.translation() = Eigen::Vector3d(62, 0, 0) - turn.linear() * Eigen::Vector3d(62, 0, 0);
  const MergeJudgement j = judge_merge(turn, Eigen::Isometry3d::Identity(), a, b);
  ASSERT_TRUE(j.overlap && j.start);
  EXPECT_TRUE(j.start->wrong);
  EXPECT_GT(j.start->trans_err_m, 2.0);
  EXPECT_FALSE(j.overlap->error.wrong);
  EXPECT_LT(j.overlap->error.trans_err_m, 0.1);
  EXPECT_NEAR(j.overlap->error.rot_err_deg, 2.0, 1e-9);
}

// Samples of W paired a little apart in time while the robot turns: the median is the true W.
TEST(MedianDriftFrame, CancelsTimingJitterAndStraddlesPi) {
  std::vector<Eigen::Isometry3d> w;
  for (double dyaw : {-3.0, 2.5, 0.0, 3.1, -2.0}) w.push_back(pose(1, 2, 179 + dyaw));
  w.push_back(pose(40, -30, 0));  // an outlier (a step that took long)
  const auto m = median_drift_frame(w);
  ASSERT_TRUE(m.has_value());
  EXPECT_NEAR(Eigen::AngleAxisd((pose(1, 2, 179).inverse() * *m).rotation()).angle() * 180 / M_PI, 0.0, 1e-9);
  EXPECT_NEAR((m->translation() - Eigen::Vector3d(1, 2, 0)).norm(), 0, 1e-9);
  EXPECT_FALSE(median_drift_frame({}).has_value());
}

TEST(MergeErrorAtOverlap, NoSuperimposedKeyframesFallsBackToTheStart) {
  const ShoveCase c;
  const Eigen::Isometry3d far = pose(500, 0, 0) * c.true_start();
  const MergeJudgement j = judge_merge(far, c.true_start(), c.a, c.b);
  EXPECT_FALSE(j.overlap.has_value());
  EXPECT_STREQ(j.judged(), "start");
  ASSERT_NE(j.primary(), nullptr);
  EXPECT_TRUE(j.primary()->wrong);
  const MergeJudgement none = judge_merge(far, std::nullopt, {}, {});
  EXPECT_EQ(none.primary(), nullptr);
  EXPECT_STREQ(none.judged(), "none");
  RunReport rep;
  add_merge(rep, record(1, 2), none);
  EXPECT_FALSE(rep.merges[0].trans_err_m.has_value());
  EXPECT_TRUE(rep.merges[0].judged.empty());
}

TEST(MergeErrorAtOverlap, HostileKeyframesAreSkipped) {
  ShoveCase c;
  const double nan = std::nan("");
  c.b[5].p_A = Eigen::Vector3d(nan, 0, 0);
  c.a[6].T_W_A.translation().x() = nan;
  c.b[7].T_W_A(0, 0) = std::numeric_limits<double>::infinity();
  const MergeJudgement j = judge_merge(c.true_overlap(), c.true_start(), c.a, c.b);
  ASSERT_TRUE(j.overlap.has_value());
  EXPECT_TRUE(std::isfinite(j.overlap->error.trans_err_m));
  EXPECT_FALSE(j.overlap->error.wrong);
}

TEST(PoseTrack, NearestSampleBoundedAndSpaced) {
  PoseTrack track(0.2, 3);
  EXPECT_FALSE(track.at(1.0).has_value());
  track.add(0.0, pose(0, 0, 0));
  track.add(0.1, pose(9, 9, 0));  // too close to the previous one: dropped quietly
  track.add(1.0, pose(1, 0, 0));
  track.add(std::nan(""), pose(7, 0, 0));
  track.add(2.0, pose(2, 0, 0));
  track.add(3.0, pose(3, 0, 0));  // beyond the capacity
  EXPECT_EQ(track.size(), 3u);
  EXPECT_EQ(track.dropped(), 2u);
  EXPECT_NEAR(track.at(-5)->translation().x(), 0, 1e-12);
  EXPECT_NEAR(track.at(0.4)->translation().x(), 0, 1e-12);
  EXPECT_NEAR(track.at(0.6)->translation().x(), 1, 1e-12);
  EXPECT_NEAR(track.nearest(0.6)->t_s, 1.0, 1e-12);
  EXPECT_EQ(track.window(1.0, 1.0).size(), 3u);
  EXPECT_EQ(track.window(1.5, 0.2).size(), 0u);
  EXPECT_NEAR(track.at(99)->translation().x(), 2, 1e-12);
  EXPECT_NEAR(drift_frame(pose(5, 1, 90), pose(5, 1, 90)).translation().norm(), 0, 1e-12);
}

}  // namespace
}  // namespace muitare::server
