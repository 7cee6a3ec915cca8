// An agent whose safety layer gave a path up says so (PathEvent kBlocked); the server counts it once per
// agent and step and does not take the frame for foreign traffic. Played agents with hand-built frames.
#include <gtest/gtest.h>

#include "server/app/server.hpp"
#include "shared/bus/mem/mem_bus.hpp"
#include "shared/protocol/messages.hpp"

namespace muitare::server {
namespace {

protocol::PathEvent blocked_event(uint32_t sequence, uint16_t session) {
  protocol::PathEvent ev;
  ev.sequence = sequence;
  ev.event = protocol::PathEventKind::kBlocked;
  ev.reasons = protocol::kReasonObstacle;
  ev.backoffs = 3;
  ev.session = session;
  return ev;
}

TEST(ServerPathBlocked, CountedOncePerAgentAndStepNotForeign) {
  bus::MemBus bus;
  auto server_port = bus.attach();
  auto agent_port = bus.attach();
  Server server(ServerConfig{}, *server_port);
  // Agent 2 sends its event twice before the server steps (a duplicating bus), agent 3 once.
  agent_port->send(protocol::encode(blocked_event(7, 11), 2, protocol::kServerNode), 0);
  agent_port->send(protocol::encode(blocked_event(7, 11), 2, protocol::kServerNode), 0);
  agent_port->send(protocol::encode(blocked_event(4, 12), 3, protocol::kServerNode), 0);
  bus.advance_to(1000);
  server.step(1000);
  EXPECT_EQ(server.link().counters().paths_blocked, 3u) << "every frame counted on the link";
  EXPECT_EQ(server.stats().paths_blocked, 2u) << "one replan reason per agent and step";
  EXPECT_EQ(server.link().counters().frames_foreign, 0u);
  EXPECT_EQ(server.stats().blocked_stretches, 0u) << "no planner knows these agents (no keyframe, no path yet)";
  // A later event of agent 2 is a new one.
  agent_port->send(protocol::encode(blocked_event(9, 11), 2, protocol::kServerNode), 2000);
  bus.advance_to(3000);
  server.step(3000);
  EXPECT_EQ(server.stats().paths_blocked, 3u);
}

TEST(ServerPathBlocked, HostileFramesAreCountedNotActedOn) {
  bus::MemBus bus;
  auto server_port = bus.attach();
  auto other_port = bus.attach();
  Server server(ServerConfig{}, *server_port);
  // From a node that is not an agent (a drive, say), and from an agent with a malformed payload.
  other_port->send(protocol::encode(blocked_event(1, 5), 0x7E, protocol::kServerNode), 0);
  can::Frame bad = protocol::encode(blocked_event(1, 5), 2, protocol::kServerNode);
  bad.data[4] = 0x0F;  // event kind 15: not a PathEventKind
  other_port->send(bad, 0);
  can::Frame zero_session = protocol::encode(blocked_event(1, 5), 2, protocol::kServerNode);
  zero_session.data[6] = zero_session.data[7] = 0;
  other_port->send(zero_session, 0);
  can::Frame short_frame = protocol::encode(blocked_event(1, 5), 2, protocol::kServerNode);
  short_frame.len = 3;
  other_port->send(short_frame, 0);
  bus.advance_to(1000);
  server.step(1000);
  EXPECT_EQ(server.stats().paths_blocked, 0u);
  EXPECT_EQ(server.link().counters().paths_blocked, 0u);
  EXPECT_EQ(server.link().counters().unknown_sender, 1u);
  EXPECT_EQ(server.link().counters().decode_errors, 3u);
}

}  // namespace
}  // namespace muitare::server
