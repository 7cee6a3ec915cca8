// The server's end of the CAN bus: single-frame messages (heartbeats, poses, acks), ISO-TP reassembly
// per agent (keyframe chunks in, paths out), control commands out. One object per bus; time is passed in.
#pragma once

#include <array>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "server/link/agent_registry.hpp"
#include "server/link/keyframe_assembler.hpp"
#include "shared/can/can_port.hpp"
#include "shared/protocol/isotp.hpp"
#include "shared/protocol/path_codec.hpp"

namespace muitare::server {

struct LinkConfig {
  protocol::isotp::Config isotp;     // TX_DL 64 for CAN FD (default), 8 for classic CAN
  double agent_timeout_s = 3.0;      // no heartbeat for this long: the agent is lost
  double keyframe_timeout_s = 2.0;   // deliver a keyframe with missing chunks after this wait
};

struct LinkCounters {
  uint64_t frames_in = 0;
  uint64_t frames_foreign = 0;      // not for us / not ours (other nodes' traffic, unknown types)
  uint64_t decode_errors = 0;       // single-frame messages or payloads that failed to decode
  uint64_t unknown_sender = 0;      // frames from node ids that are not agents
  uint64_t paths_sent = 0;
  uint64_t paths_replaced = 0;      // a newer path for the agent came before the older one went out
  uint64_t isotp_failures = 0;
  uint64_t commands_sent = 0;
  uint64_t acks_received = 0;
  uint64_t acks_sent = 0;           // one per heartbeat: feeds the agent's watchdog
};

class ServerLink {
 public:
  ServerLink(can::Port& port, const LinkConfig& config);

  // Reads every frame waiting on the port, runs ISO-TP, delivers keyframes, sends due frames.
  void poll(TimeUs now);

  // Queues a path for the agent (replacing one not yet started); the sequence number is assigned here.
  void send_path(AgentId agent, protocol::Path path);
  void send_command(AgentId agent, protocol::Command command, TimeUs now);

  std::vector<Keyframe> take_keyframes() { return std::exchange(keyframes_, {}); }
  std::vector<AgentEvent> take_agent_events() { return registry_.take_events(); }
  const AgentRegistry& registry() const { return registry_; }
  const LinkCounters& counters() const { return counters_; }
  const AssemblerCounters& assembler_counters() const { return assembler_.counters(); }
  const protocol::isotp::Counters& isotp_counters() const { return endpoint_->counters(); }

 private:
  void handle_frame(const can::Frame& f, TimeUs now);
  void handle_payload(AgentId agent, const uint8_t* data, size_t len, double now_s);

  can::Port& port_;
  LinkConfig config_;
  std::unique_ptr<protocol::isotp::Endpoint<protocol::kMaxAgents, 16384, protocol::kMaxPathBytes>> endpoint_;
  AgentRegistry registry_;
  KeyframeAssembler assembler_;
  std::vector<Keyframe> keyframes_;
  std::map<AgentId, protocol::Path> pending_paths_;
  std::map<AgentId, uint32_t> path_sequence_;
  uint16_t command_seq_ = 0;
  LinkCounters counters_;
};

}  // namespace muitare::server
