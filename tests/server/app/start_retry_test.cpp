// The server's kStart is repeated while the agent's heartbeats say idle (its first one was lost), and
// stops once they say exploring. The agent is played by the test with hand-built frames.
#include <gtest/gtest.h>

#include "server/app/server.hpp"
#include "shared/bus/mem/mem_bus.hpp"
#include "shared/protocol/messages.hpp"

namespace muitare::server {
namespace {

// The played agent's heartbeat: its 4-bit counter advances with every one sent.
void send_heartbeat(can::Port& port, protocol::NodeId agent, protocol::AgentState state, uint16_t session,
                    uint8_t& counter, TimeUs now) {
  protocol::Heartbeat hb;
  hb.state = state;
  hb.counter = counter;
  counter = static_cast<uint8_t>((counter + 1) & 0x0F);
  hb.session = session;
  port.send(protocol::encode(hb, agent, protocol::kServerNode), now);
}

TEST(ServerStart, ALostStartIsResentWhileTheAgentSaysIdleAndStopsWhenItExplores) {
  bus::MemBus bus;
  auto server_port = bus.attach();
  auto agent_port = bus.attach();
  ServerConfig cfg;
  cfg.unheard_start_s = 0;  // this played agent never sends a keyframe: the restart rule is tested below
  Server server(cfg, *server_port);
  constexpr protocol::NodeId kAgent = 2;
  protocol::AgentState state = protocol::AgentState::kIdle;
  int starts = 0, starts_after_exploring = 0;
  uint8_t counter = 0;
  for (TimeUs now = 0; now <= 8'000'000; now += 10'000) {
    if (now % 500'000 == 0) send_heartbeat(*agent_port, kAgent, state, 9, counter, now);  // 2 Hz
    bus.advance_to(now);
    server.step(now);
    bus.advance_to(now + 5'000);
    can::Frame f;
    while (agent_port->receive(f, nullptr) == can::ReceiveResult::kFrame) {
      protocol::ControlCommand c;
      if (protocol::decode(f, c) != Status::kOk || c.command != protocol::Command::kStart) continue;
      EXPECT_EQ(c.session, 9);
      ++starts;
      if (state == protocol::AgentState::kExploring) ++starts_after_exploring;
      // The first start is "lost": only the second one takes the agent out of idle.
      if (starts == 2) state = protocol::AgentState::kExploring;
    }
  }
  EXPECT_EQ(starts, 2) << "one lost, one repeated about a second later, none once exploring";
  EXPECT_EQ(starts_after_exploring, 0);
  EXPECT_EQ(server.stats().starts_sent, 2u);
  EXPECT_EQ(server.stats().starts_resent, 1u);
}

// Repeats are bounded by the retry period however often heartbeats come (a duplicating bus).
TEST(ServerStart, RepeatsAreRateLimited) {
  bus::MemBus bus;
  auto server_port = bus.attach();
  auto agent_port = bus.attach();
  ServerConfig cfg;
  cfg.start_retry_s = 1.0;
  Server server(cfg, *server_port);
  int starts = 0;
  uint8_t counter = 0;
  for (TimeUs now = 0; now < 10'000'000; now += 10'000) {
    // A heartbeat every 50 ms, all saying idle (the agent never starts).
    if (now % 50'000 == 0) send_heartbeat(*agent_port, 1, protocol::AgentState::kIdle, 4, counter, now);
    bus.advance_to(now);
    server.step(now);
    bus.advance_to(now + 5'000);
    can::Frame f;
    while (agent_port->receive(f, nullptr) == can::ReceiveResult::kFrame) {
      protocol::ControlCommand c;
      if (protocol::decode(f, c) == Status::kOk && c.command == protocol::Command::kStart) ++starts;
    }
  }
  EXPECT_GE(starts, 9);
  EXPECT_LE(starts, 11) << "at most one per second";
}

}  // namespace
}  // namespace muitare::server
