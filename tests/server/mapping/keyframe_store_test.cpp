#include "server/mapping/keyframe_store.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace muitare::server {
namespace {

Keyframe make(AgentId a, uint32_t id, uint32_t session = 0, double x = 0) {
  Keyframe kf;
  kf.agent = a;
  kf.id = id;
  kf.session = session;
  kf.T_A_S.translation() = Eigen::Vector3d(x, 0, 0);
  kf.points_S = {{1, 0, 0}, {0, 1, 0}};
  return kf;
}

TEST(KeyframeStore, GroupsBySessionAndMeasuresPathLength) {
  KeyframeStore store;
  EXPECT_EQ(store.add(make(1, 0, 0, 0)).verdict, KeyframeVerdict::kAccepted);
  EXPECT_EQ(store.add(make(1, 1, 0, 2)).verdict, KeyframeVerdict::kAccepted);
  const auto out = store.add(make(1, 0, 1, 5));  // reboot: new session restarts ids
  EXPECT_EQ(out.verdict, KeyframeVerdict::kAccepted);
  EXPECT_TRUE(out.new_segment);
  EXPECT_EQ(store.segment_ids().size(), 2u);
  EXPECT_EQ(*store.current_segment(1), (SegmentId{1, 1}));
  EXPECT_DOUBLE_EQ(store.segment({1, 0})->keyframes[1].path_length_m, 2.0);
}

TEST(KeyframeStore, RejectsBadInputWithAReason) {
  KeyframeStore store;
  EXPECT_EQ(store.add(make(0, 0)).verdict, KeyframeVerdict::kBadAgent);
  Keyframe empty = make(1, 0);
  empty.points_S.clear();
  EXPECT_EQ(store.add(empty).verdict, KeyframeVerdict::kEmpty);
  Keyframe all_nan = make(1, 0);
  all_nan.points_S = {{std::numeric_limits<float>::quiet_NaN(), 0, 0}};
  EXPECT_EQ(store.add(all_nan).verdict, KeyframeVerdict::kEmpty);
  Keyframe bad_pose = make(1, 0);
  bad_pose.T_A_S.translation().x() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(store.add(bad_pose).verdict, KeyframeVerdict::kNonFinitePose);
  Keyframe scaled = make(1, 0);
  scaled.T_A_S.linear() *= 2.0;
  EXPECT_EQ(store.add(scaled).verdict, KeyframeVerdict::kNonFinitePose);

  Keyframe some_nan = make(1, 5);
  some_nan.points_S.push_back({0, std::numeric_limits<float>::quiet_NaN(), 0});
  const auto ok = store.add(some_nan);
  EXPECT_EQ(ok.verdict, KeyframeVerdict::kAccepted);
  EXPECT_EQ(ok.dropped_points, 1u);
  EXPECT_EQ(store.add(make(1, 5)).verdict, KeyframeVerdict::kDuplicate);
  EXPECT_EQ(store.add(make(1, 3)).verdict, KeyframeVerdict::kOutOfOrder);
  EXPECT_EQ(store.add(make(1, 9, 1)).verdict, KeyframeVerdict::kAccepted);
  EXPECT_EQ(store.add(make(1, 10, 0)).verdict, KeyframeVerdict::kOutOfOrder);  // old session after a reboot
  EXPECT_EQ(store.keyframe_count(), 2u);
}

TEST(TrajectoryGraph, AStarTakesTheShortcutWhereTheTrajectoryCrossesItself) {
  // A U-turn: out along y = 0, back along y = 1 (1 m apart, linked at radius 1.5 m).
  Segment seg;
  for (int i = 0; i < 10; ++i) {
    StoredKeyframe k;
    k.T_A_S.translation() = Eigen::Vector3d(i, 0, 0);
    seg.keyframes.push_back(k);
  }
  for (int i = 9; i >= 0; --i) {
    StoredKeyframe k;
    k.T_A_S.translation() = Eigen::Vector3d(i, 1, 0);
    seg.keyframes.push_back(k);
  }
  const auto path = trajectory_path(seg, 19, 0, 1.5);  // from (0,1) to (0,0)
  ASSERT_FALSE(path.empty());
  EXPECT_EQ(path.front(), 19u);
  EXPECT_EQ(path.back(), 0u);
  EXPECT_LE(path.size(), 3u);  // direct link, not the 19-step way round
  const auto along = trajectory_path(seg, 0, 9, 0.5);  // no shortcuts at 0.5 m
  EXPECT_EQ(along.size(), 10u);
  EXPECT_TRUE(trajectory_path(seg, 0, 99, 1.5).empty());
  EXPECT_EQ(nearest_keyframe(seg, Eigen::Vector3d(4.1, 0.9, 0)), 15u);  // (4, 1) is the 16th keyframe
}

}  // namespace
}  // namespace muitare::server
