// How a verifying agent's path is followed (session 7, issue #8): the two causes of true HIL candidates
// that never merged, each constructed on the state machine's overlap scenario.
// - The server sends the look-ahead path from the waypoint nearest the agent onward; the engine must not
//   keep waiting for an earlier waypoint the agent is no longer sent to (HIL run 7: 50 s circling).
// - A first waypoint the agent does not reach is given up after verify_waypoint_timeout_s.
// - With nothing of the other agent's trajectory left to repeat, the other agent (free) verifies instead,
//   with eq. 3 still measured from the first active merge (HIL run 9: held 52 s, rejected on low gain).
#include <gtest/gtest.h>

#include <algorithm>

#include "server/merge/merge_engine.hpp"
#include "tests/server/merge/scenario.hpp"

namespace muitare::server::merge {
namespace {

test::ScriptedAgent agent(AgentId id, const Eigen::Isometry3d& T_W_A, std::vector<Eigen::Vector2d> route) {
  test::ScriptedAgent a;
  a.id = id;
  a.T_W_A = T_W_A;
  a.pos_W = T_W_A.translation().head<2>();
  a.yaw_W = std::atan2(T_W_A.linear()(1, 0), T_W_A.linear()(0, 0));
  a.route_W = std::move(route);
  return a;
}

size_t count(const std::vector<MergeEvent>& ev, MergeEvent::Kind k, AgentId agent) {
  return static_cast<size_t>(
      std::count_if(ev.begin(), ev.end(), [&](const MergeEvent& e) { return e.kind == k && e.agent == agent; }));
}

// The state machine test's scenario: agent 1 drives y = 5 and up and down x = 35; agent 2 drives y = 25
// and then 8 m down x = 35 (the overlap). Agent 1 is sent to verify (only its pose is known at first).
class VerificationPath : public ::testing::Test {
 protected:
  void start(const MergeConfig& cfg) {
    engine = std::make_unique<MergeEngine>(cfg);
    world = test::overlap_scenario().world;
    a1 = agent(1, test::planar(5, 5, 0), {{35, 5}, {35, 23}, {35, 5}, {10, 5}});
    a2 = agent(2, test::planar(20, 25, 0.2), {{35, 25}, {35, 17}});
    for (auto* a : {&a1, &a2}) {
      test::Lidar lidar;
      double t = 0;
      while (a->route_next < a->route_W.size()) {
        a->step(0.5, nullptr);
        t += 0.5;
        if (a->keyframe_due()) {
          ASSERT_EQ(engine->add_keyframe(a->make_keyframe(world, lidar, t, rng)), KeyframeVerdict::kAccepted);
        }
      }
    }
    engine->update(100.0, {at1({10, 5})});
    ASSERT_EQ(engine->verification_requests().size(), 1u);
    const Eigen::Vector3d goal_A = engine->verification_requests()[0].waypoints_A.back();
    overlap_W = (a1.T_W_A * goal_A).head<2>();
    engine->update(101.0, {at1(overlap_W)});
    ASSERT_EQ(engine->candidates()[0].state, CandidateState::kActiveMerge);
    engine->take_events();
  }
  AgentPose at1(const Eigen::Vector2d& p_W) const { return AgentPose{1, a1.T_W_A.inverse() * test::planar(p_W.x(), p_W.y(), 0)}; }
  AgentPose at1_A(const Eigen::Vector3d& p_A) const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = p_A;
    return AgentPose{1, T};
  }
  AgentPose at2(const Eigen::Vector2d& p_W) const { return AgentPose{2, a2.T_W_A.inverse() * test::planar(p_W.x(), p_W.y(), 0)}; }
  const std::vector<Eigen::Vector3d>& waypoints() const { return engine->verification_requests().at(0).waypoints_A; }

  test::World world;
  test::ScriptedAgent a1, a2;
  std::mt19937 rng{7};
  std::unique_ptr<MergeEngine> engine;
  Eigen::Vector2d overlap_W;
};

TEST_F(VerificationPath, TheRequestStartsAtTheWaypointTheAgentIsSentTo) {
  start(MergeConfig{});
  const std::vector<Eigen::Vector3d> before = waypoints();
  // A waypoint well into the path (more than 2 reach radii from the first) for the agent to stand at.
  size_t k = 0;
  while (k < before.size() && (before[k] - before[0]).norm() <= 4.5) ++k;
  ASSERT_LT(k + 2, before.size()) << "the scenario's look-ahead path is too short for this test";
  engine->update(102.0, {at1_A(before[k])});
  ASSERT_EQ(engine->verification_requests().size(), 1u);
  const auto& now = waypoints();
  // Everything up to the agent's waypoint is gone (the server would no longer send it there), the rest
  // of the path is kept in order.
  ASSERT_FALSE(now.empty());
  EXPECT_LE(now.size(), before.size() - k - 1);
  EXPECT_TRUE(std::equal(now.begin(), now.end(), before.end() - static_cast<long>(now.size())));
  // The first waypoint is the one nearest to the agent: what the server sends is what the engine waits for.
  for (const auto& p : now) EXPECT_LE((now.front() - before[k]).norm(), (p - before[k]).norm() + 1e-9);
}

TEST_F(VerificationPath, AFirstWaypointNotReachedInTimeIsGivenUp) {
  MergeConfig cfg;
  cfg.verify_waypoint_timeout_s = 10;
  start(cfg);
  const std::vector<Eigen::Vector3d> before = waypoints();
  ASSERT_GE(before.size(), 2u);
  // The agent stays where the active merge started (the first waypoint is the nearest, beyond reach).
  engine->update(106.0, {at1(overlap_W)});
  EXPECT_EQ(waypoints(), before);
  engine->update(112.0, {at1(overlap_W)});
  ASSERT_EQ(engine->verification_requests().size(), 1u);
  ASSERT_FALSE(waypoints().empty());
  EXPECT_NE(waypoints().front(), before.front());
  EXPECT_EQ(engine->candidates()[0].state, CandidateState::kActiveMerge);
}

TEST_F(VerificationPath, WithNothingLeftToRepeatTheOtherAgentVerifiesOnTheSameGainClock) {
  start(MergeConfig{});
  const double t0 = 101.0;
  double t = t0;
  const Eigen::Vector2d a2_end{35, 17};
  // Agent 1 drives through every waypoint it is given until agent 2's key poses are all repeated.
  for (int i = 0; i < 40 && !waypoints().empty(); ++i) {
    t += 0.5;
    engine->update(t, {at1_A(waypoints().front()), at2(a2_end)});
    ASSERT_EQ(engine->verification_requests().size(), 1u);
  }
  ASSERT_TRUE(waypoints().empty()) << "agent 1 was still given waypoints";
  ASSERT_LT(t, t0 + 20);  // time left on eq. 3's clock (no new pairs: about 30 s from t0)
  EXPECT_EQ(engine->verification_requests()[0].agent, 1u);
  auto ev = engine->take_events();
  EXPECT_EQ(count(ev, MergeEvent::Kind::kVerificationStarted, 2), 0u);
  // Holding position adds nothing: after verification_handover_after_s agent 2 takes over.
  for (int i = 0; i < 8; ++i) {
    t += 1.0;
    engine->update(t, {at2(a2_end)});
  }
  ev = engine->take_events();
  EXPECT_EQ(count(ev, MergeEvent::Kind::kAgentReleased, 1), 1u);
  EXPECT_EQ(count(ev, MergeEvent::Kind::kVerificationStarted, 2), 1u);
  ASSERT_EQ(engine->verification_requests().size(), 1u);
  EXPECT_EQ(engine->verification_requests()[0].agent, 2u);
  EXPECT_EQ(engine->candidates()[0].verifying_agent, 2u);
  // No new evidence: the connection is still removed on eq. 3 about 30 s after the first active merge
  // began, not 30 s after the handover (an alias is not held longer).
  while (t < t0 + 45 && engine->candidates()[0].state != CandidateState::kRejected) {
    t += 1.0;
    engine->update(t, {at2(a2_end)});
  }
  EXPECT_EQ(engine->candidates()[0].state, CandidateState::kRejected);
  EXPECT_EQ(engine->candidates()[0].reason, RejectReason::kLowGain);
  EXPECT_LE(t, t0 + 31);
  // Only once: the other agent is not handed back again.
  ev = engine->take_events();
  EXPECT_EQ(count(ev, MergeEvent::Kind::kVerificationStarted, 1), 0u);
}

}  // namespace
}  // namespace muitare::server::merge
