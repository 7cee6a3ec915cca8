#include "server/link/agent_registry.hpp"

#include <gtest/gtest.h>

namespace muitare::server {
namespace {

protocol::Heartbeat hb(uint16_t session, uint8_t counter) {
  protocol::Heartbeat h;
  h.session = session;
  h.counter = counter;
  h.state = protocol::AgentState::kExploring;
  return h;
}

TEST(AgentRegistry, JoinRebootLossAndReturn) {
  AgentRegistry reg(3.0);
  reg.on_heartbeat(1, hb(10, 0), 0.0);
  reg.on_heartbeat(1, hb(10, 1), 0.5);
  auto ev = reg.take_events();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, AgentEventKind::kJoined);
  reg.on_heartbeat(1, hb(11, 0), 1.0);
  ev = reg.take_events();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, AgentEventKind::kRebooted);
  EXPECT_EQ(ev[0].session, 11);
  reg.update(5.0);
  ev = reg.take_events();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, AgentEventKind::kLost);
  EXPECT_FALSE(reg.find(1)->online);
  reg.on_heartbeat(1, hb(11, 1), 6.0);
  ev = reg.take_events();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, AgentEventKind::kReturned);
}

TEST(AgentRegistry, CountsHeartbeatGapsAndIgnoresPosesOfUnknownAgents) {
  AgentRegistry reg(3.0);
  protocol::OdometryPose p;
  p.x = 3;
  reg.on_pose(4, p, 0.0);
  EXPECT_EQ(reg.find(4), nullptr);
  reg.on_heartbeat(4, hb(1, 14), 0.0);
  reg.on_heartbeat(4, hb(1, 2), 1.0);  // 15, 0, 1 missed
  EXPECT_EQ(reg.find(4)->heartbeat_gaps, 3u);
  reg.on_pose(4, p, 1.0);
  EXPECT_TRUE(reg.find(4)->has_pose);
  EXPECT_FLOAT_EQ(static_cast<float>(reg.find(4)->x), 3.0f);
}

}  // namespace
}  // namespace muitare::server
