// The adaptive merge state machine driven by hand: keyframes from scripted drives, poses chosen by the
// test, transitions checked one by one (Alg. 1-2), plus reboots and hostile keyframes.
#include <gtest/gtest.h>

#include <limits>

#include "server/merge/inner_connection.hpp"
#include "server/merge/merge_engine.hpp"
#include "tests/server/merge/scenario.hpp"

namespace muitare::server::merge {
namespace {

// Drives an agent along a route (world frame) and feeds its keyframes to the engine.
void drive(MergeEngine& engine, test::ScriptedAgent& a, const test::World& world, std::mt19937& rng,
           double* t = nullptr) {
  test::Lidar lidar;
  double local_t = 0;
  double& now = t ? *t : local_t;
  while (a.route_next < a.route_W.size()) {
    a.step(0.5, nullptr);
    now += 0.5;
    if (a.keyframe_due()) {
      ASSERT_EQ(engine.add_keyframe(a.make_keyframe(world, lidar, now, rng)), KeyframeVerdict::kAccepted);
    }
  }
}

test::ScriptedAgent agent(AgentId id, const Eigen::Isometry3d& T_W_A, std::vector<Eigen::Vector2d> route,
                          uint32_t session = 0) {
  test::ScriptedAgent a;
  a.id = id;
  a.session = session;
  a.T_W_A = T_W_A;
  a.pos_W = T_W_A.translation().head<2>();
  a.yaw_W = std::atan2(T_W_A.linear()(1, 0), T_W_A.linear()(0, 0));
  a.route_W = std::move(route);
  return a;
}

bool has(const std::vector<MergeEvent>& ev, MergeEvent::Kind k) {
  return std::any_of(ev.begin(), ev.end(), [&](const MergeEvent& e) { return e.kind == k; });
}

class StateMachine : public ::testing::Test {
 protected:
  void SetUp() override {
    world = test::overlap_scenario().world;
    // Agent 1: along y = 5, up x = 35 and back down, then west: ends far from the x = 35 overlap.
    a1 = agent(1, test::planar(5, 5, 0), {{35, 5}, {35, 23}, {35, 5}, {10, 5}});
    // Agent 2: along y = 25 (never seen by agent 1), then down x = 35 (agent 1's stretch) for 8 m.
    a2 = agent(2, test::planar(20, 25, 0.2), {{35, 25}, {35, 17}});
    drive(engine, a1, world, rng);
    drive(engine, a2, world, rng);
  }
  AgentPose pose_of(const test::ScriptedAgent& a, const Eigen::Vector2d& p_W) const {
    return AgentPose{a.id, a.T_W_A.inverse() * test::planar(p_W.x(), p_W.y(), 0)};
  }
  test::World world;
  test::ScriptedAgent a1, a2;
  std::mt19937 rng{7};
  MergeEngine engine;
};

TEST_F(StateMachine, DetectedThenBackToOverlapThenActiveMergeThenRejectedOnLowGain) {
  auto ev = engine.take_events();
  ASSERT_TRUE(has(ev, MergeEvent::Kind::kCandidateDetected));
  auto cands = engine.candidates();
  ASSERT_EQ(cands.size(), 1u);
  EXPECT_EQ(cands[0].state, CandidateState::kDetected);
  EXPECT_LT(cands[0].w, engine.config().merge_threshold);
  // The inner connection is eq. 1 of the candidate's own numbers.
  EXPECT_NEAR(cands[0].w, inner_connection(cands[0].descriptor_sq_sum, cands[0].overlap_length, 20.0, 1e-6), 1e-12);

  // Only agent 1 reports a pose (agent 2 is not available): agent 1 is sent back along its own trajectory.
  engine.update(100.0, {pose_of(a1, {10, 5})});
  ev = engine.take_events();
  ASSERT_TRUE(has(ev, MergeEvent::Kind::kVerificationStarted));
  ASSERT_EQ(engine.verification_requests().size(), 1u);
  auto req = engine.verification_requests()[0];
  EXPECT_EQ(req.agent, 1);
  EXPECT_EQ(req.phase, VerificationPhase::kBackToOverlap);
  ASSERT_GE(req.waypoints_A.size(), 5u);
  // Back along its own trajectory: every waypoint is near one of its own lanes (y = 5 or x = 35 in W).
  for (const auto& p_A : req.waypoints_A) {
    const Eigen::Vector3d p_W = a1.T_W_A * p_A;
    EXPECT_TRUE(std::abs(p_W.y() - 5) < 0.5 || std::abs(p_W.x() - 35) < 0.5) << p_W.transpose();
  }
  const Eigen::Vector3d goal_W = a1.T_W_A * req.waypoints_A.back();
  EXPECT_NEAR(goal_W.x(), 35, 0.5);
  EXPECT_GT(goal_W.y(), 15);

  // Halfway there: still going back.
  engine.update(110.0, {pose_of(a1, {30, 5})});
  EXPECT_EQ(engine.candidates()[0].state, CandidateState::kBackToOverlap);
  // At the overlap: active merge along agent 2's key poses (y = 25 lane), transformed into A_1.
  engine.update(120.0, {pose_of(a1, goal_W.head<2>())});
  ev = engine.take_events();
  ASSERT_TRUE(has(ev, MergeEvent::Kind::kActiveMergeStarted));
  ASSERT_EQ(engine.verification_requests().size(), 1u);
  req = engine.verification_requests()[0];
  EXPECT_EQ(req.phase, VerificationPhase::kActiveMerge);
  ASSERT_FALSE(req.waypoints_A.empty());
  double expected = travel_estimate(engine.candidates()[0].w, 0.8, 20.0);
  expected = std::clamp(expected, 5.0, 60.0);
  EXPECT_NEAR(req.planned_distance_m, expected, 1e-9);
  for (const auto& p_A : req.waypoints_A) {
    const Eigen::Vector3d p_W = a1.T_W_A * p_A;  // where agent 2 has been, if T is right
    EXPECT_TRUE(std::abs(p_W.y() - 25) < 0.5 || std::abs(p_W.x() - 35) < 0.5) << p_W.transpose();
  }

  // No new matching keyframes: the gain (eq. 3) decays below its threshold and the connection is removed.
  engine.update(130.0, {pose_of(a1, goal_W.head<2>())});
  EXPECT_EQ(engine.candidates()[0].state, CandidateState::kActiveMerge);
  engine.update(160.0, {pose_of(a1, goal_W.head<2>())});
  ev = engine.take_events();
  EXPECT_TRUE(has(ev, MergeEvent::Kind::kRejected));
  EXPECT_TRUE(has(ev, MergeEvent::Kind::kAgentReleased));
  EXPECT_EQ(engine.candidates()[0].state, CandidateState::kRejected);
  EXPECT_EQ(engine.candidates()[0].reason, RejectReason::kLowGain);
  EXPECT_TRUE(engine.verification_requests().empty());
  EXPECT_EQ(engine.submaps().size(), 2u);
}

TEST_F(StateMachine, TheAgentNearerTheOverlapVerifies) {
  engine.update(100.0, {pose_of(a1, {10, 5}), pose_of(a2, {35, 17})});
  ASSERT_EQ(engine.verification_requests().size(), 1u);
  EXPECT_EQ(engine.verification_requests()[0].agent, 2);
}

TEST_F(StateMachine, SmmrAndMuiTareDifferOnTheSameEvidence) {
  MergeConfig smmr;
  smmr.strategy = MergeStrategy::kSmmr;
  MergeEngine e2(smmr);
  std::mt19937 r2(7);
  auto b1 = agent(1, test::planar(5, 5, 0), {{35, 5}, {35, 23}, {35, 5}, {10, 5}});
  auto b2 = agent(2, test::planar(20, 25, 0.2), {{35, 25}, {35, 17}});
  drive(e2, b1, world, r2);
  drive(e2, b2, world, r2);
  e2.update(100.0, {});
  ASSERT_EQ(e2.submaps().size(), 1u);  // merged at once, no verification
  EXPECT_TRUE(e2.verification_requests().empty());
  const auto in = e2.submap_of(2);
  ASSERT_TRUE(in.has_value());
  // T_M_A2 with M = A_1 (anchor agent 1): compare with the ground truth.
  const Eigen::Isometry3d truth = a1.T_W_A.inverse() * a2.T_W_A;
  EXPECT_LT((in->second.translation() - truth.translation()).norm(), 0.2);
}

TEST(MergeEngine, ARebootIsANewSegmentMergedAgain) {
  const auto world = test::overlap_scenario().world;
  std::mt19937 rng(3);
  MergeEngine engine;
  auto a1 = agent(1, test::planar(5, 5, 0), {{35, 5}, {35, 25}});
  auto a2 = agent(2, test::planar(33, 5, 3.14159), {{5, 5}});  // 28 m of agent 1's lane: merges at once
  drive(engine, a1, world, rng);
  drive(engine, a2, world, rng);
  engine.update(100, {});
  ASSERT_EQ(engine.submaps().size(), 1u);
  // Agent 2 reboots at (5, 5) facing east: new odometry origin, new session, ids restart.
  auto a2b = agent(2, test::planar(5, 5, 0), {{30, 5}}, 1);
  drive(engine, a2b, world, rng);
  engine.update(200, {});
  const auto in = engine.submap_of(2);
  ASSERT_TRUE(in.has_value());
  EXPECT_EQ(in->first->members.size(), 3u);  // agent 1, agent 2 session 0, agent 2 session 1
  const Eigen::Isometry3d truth = a1.T_W_A.inverse() * a2b.T_W_A;
  EXPECT_LT((in->second.translation() - truth.translation()).norm(), 0.2);
  EXPECT_GE(engine.stats().merges, 2u);  // a third, redundant edge closes a consistent cycle
  EXPECT_EQ(engine.stats().rejections, 0u);
}

TEST(MergeEngine, HostileKeyframesAreCountedNotFatal) {
  MergeEngine engine;
  Keyframe kf;
  kf.agent = 1;
  kf.id = 1;
  EXPECT_EQ(engine.add_keyframe(kf), KeyframeVerdict::kEmpty);
  kf.points_S = {{1, 1, 1}, {std::numeric_limits<float>::quiet_NaN(), 0, 0}};
  EXPECT_EQ(engine.add_keyframe(kf), KeyframeVerdict::kAccepted);
  EXPECT_EQ(engine.add_keyframe(kf), KeyframeVerdict::kDuplicate);
  kf.id = 0;
  EXPECT_EQ(engine.add_keyframe(kf), KeyframeVerdict::kOutOfOrder);
  kf.id = 2;
  kf.T_A_S.matrix()(0, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(engine.add_keyframe(kf), KeyframeVerdict::kNonFinitePose);
  kf.T_A_S = Eigen::Isometry3d::Identity();
  kf.agent = 0;
  EXPECT_EQ(engine.add_keyframe(kf), KeyframeVerdict::kBadAgent);
  AgentPose bad{1, Eigen::Isometry3d::Identity()};
  bad.T_A_B.matrix()(1, 3) = std::numeric_limits<double>::infinity();
  engine.update(1.0, {bad, AgentPose{9, Eigen::Isometry3d::Identity()}});  // unknown agent, NaN pose
  const auto& s = engine.stats();
  EXPECT_EQ(s.keyframes_accepted, 1u);
  EXPECT_EQ(s.rejected_empty, 1u);
  EXPECT_EQ(s.rejected_duplicate, 1u);
  EXPECT_EQ(s.rejected_out_of_order, 1u);
  EXPECT_EQ(s.rejected_nonfinite, 1u);
  EXPECT_EQ(s.rejected_bad_agent, 1u);
  EXPECT_EQ(s.nonfinite_points_dropped, 1u);
  EXPECT_EQ(engine.submaps().size(), 1u);
  EXPECT_FALSE(engine.submap_of(9).has_value());
}

TEST(MergeStrategy, ParsesNames) {
  MergeStrategy s;
  EXPECT_TRUE(parse_strategy("smmr", &s));
  EXPECT_EQ(s, MergeStrategy::kSmmr);
  EXPECT_TRUE(parse_strategy("mui-tare", &s));
  EXPECT_EQ(s, MergeStrategy::kMuiTare);
  EXPECT_FALSE(parse_strategy("nope", &s));
  EXPECT_FALSE(parse_strategy(nullptr, &s));
}

}  // namespace
}  // namespace muitare::server::merge
