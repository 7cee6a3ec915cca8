// The server's end of the CAN bus: single-frame messages (heartbeats, poses, acks), ISO-TP reassembly
// per agent (keyframe chunks in, paths out), control commands out. One object per bus; time is passed in.
#pragma once

#include <array>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <tuple>
#include <vector>

#include "server/link/agent_registry.hpp"
#include "server/link/keyframe_assembler.hpp"
#include "server/link/keyframe_stream_receiver.hpp"
#include "server/link/path_delivery.hpp"
#include "shared/can/can_port.hpp"
#include "shared/protocol/isotp.hpp"
#include "shared/protocol/path_codec.hpp"

namespace muitare::server {

// The server's ISO-TP settings: the ISO defaults except N_Bs, the wait for an agent's flow control. A
// lost flow-control frame would stall that agent's path transfers for the ISO default of 1 s; agents
// answer within a link poll (2 ms), so 250 ms is still a wide margin on a bridged bus.
inline protocol::isotp::Config server_isotp_config() {
  protocol::isotp::Config c;
  c.n_bs_us = 250'000;
  return c;
}

struct LinkConfig {
  protocol::isotp::Config isotp = server_isotp_config();  // TX_DL 64 for CAN FD (default), 8 for classic CAN
  PathDeliveryConfig path_delivery;  // re-send of unacknowledged paths
  double agent_timeout_s = 3.0;      // no heartbeat for this long: the agent is lost
  double keyframe_timeout_s = 2.0;   // deliver a keyframe with missing chunks after this wait
  // The agent keeps this many keyframes for sending and re-sending (firmware config::kKeyframeQueue):
  // once a chunk of a keyframe this many ids newer arrives, an incomplete one is delivered as it is.
  uint32_t agent_keyframes_held = 2;
  // Answer every keyframe chunk with a KeyframeAck (which chunks of its window are held), so the
  // agent re-sends only what is missing (docs/faults.md). false: the agent sends every chunk once.
  bool acknowledge_chunks = true;
};

struct LinkCounters {
  uint64_t frames_in = 0;
  uint64_t frames_foreign = 0;      // not for us / not ours (other nodes' traffic, unknown types)
  uint64_t decode_errors = 0;       // single-frame messages or payloads that failed to decode
  uint64_t unknown_sender = 0;      // frames from node ids that are not agents
  uint64_t paths_sent = 0;           // path messages started, re-sends included (path_delivery().resends)
  uint64_t paths_replaced = 0;      // a newer path for the agent came before the older one went out
  uint64_t isotp_failures = 0;
  uint64_t commands_sent = 0;
  uint64_t acks_received = 0;
  uint64_t command_acks = 0;        // acks of control commands (any verdict)
  uint64_t acks_sent = 0;           // one per heartbeat: feeds the agent's watchdog
  uint64_t keyframe_acks_sent = 0;  // KeyframeAck frames: one per ISO-TP chunk, one per window and poll for stream frames
  uint64_t paths_blocked = 0;       // PathEvent kBlocked: an agent's safety layer gave a path up
};

// An agent gave up a path it had accepted (PathEvent kBlocked): its safety layer could not get along it
// after its back-offs and it now stands still, waiting for a new path.
struct PathBlocked {
  AgentId agent = 0;
  uint16_t session = 0;
  uint32_t sequence = 0;  // the path's sequence number (which copy the agent had)
  uint8_t reasons = 0;    // protocol::PathEventReason bits
  uint8_t backoffs = 0;
  double time_s = 0;
};

class ServerLink {
 public:
  ServerLink(can::Port& port, const LinkConfig& config);

  // Reads every frame waiting on the port, runs ISO-TP, delivers keyframes, sends due frames.
  void poll(TimeUs now);

  // Queues a path for the agent (replacing the current one); sequence numbers are assigned here, one
  // per copy sent (the first and each re-send of an unacknowledged path).
  void send_path(AgentId agent, protocol::Path path);
  void send_command(AgentId agent, protocol::Command command, TimeUs now);

  std::vector<Keyframe> take_keyframes() { return std::exchange(keyframes_, {}); }
  std::vector<AgentEvent> take_agent_events() { return registry_.take_events(); }
  std::vector<PathBlocked> take_blocked_paths() { return std::exchange(blocked_paths_, {}); }
  const AgentRegistry& registry() const { return registry_; }
  const LinkCounters& counters() const { return counters_; }
  const AssemblerCounters& assembler_counters() const { return assembler_.counters(); }
  const StreamCounters& stream_counters() const { return stream_.counters(); }
  const protocol::isotp::Counters& isotp_counters() const { return endpoint_->counters(); }
  // Path acknowledgements and re-sends, summed over agents.
  PathDeliveryCounters path_delivery() const;
  // The agent's current path delivery (latest copy's sequence, acknowledged or not); nullptr if none.
  const PathDelivery* path_delivery_of(AgentId agent) const;

 private:
  void handle_frame(const can::Frame& f, TimeUs now);
  void handle_payload(AgentId agent, const uint8_t* data, size_t len, TimeUs now);
  void send_keyframe_ack(const ChunkReceipt& receipt, TimeUs now);
  void send_stream_acks(TimeUs now);

  can::Port& port_;
  LinkConfig config_;
  std::unique_ptr<protocol::isotp::Endpoint<protocol::kMaxAgents, 16384, protocol::kMaxPathBytes>> endpoint_;
  AgentRegistry registry_;
  KeyframeAssembler assembler_;
  KeyframeStreamReceiver stream_;
  // Stream frames are acknowledged once per window and poll (the receipt is cumulative), not per frame.
  std::map<std::tuple<AgentId, uint16_t, uint32_t, uint8_t>, uint8_t> stream_acks_;
  std::vector<Keyframe> keyframes_;
  std::vector<PathBlocked> blocked_paths_;  // bounded by the caller taking them every step
  void send_due_paths(TimeUs now);

  std::map<AgentId, protocol::Path> current_paths_;  // the newest path per agent, until superseded
  std::map<AgentId, PathDelivery> delivery_;
  std::map<AgentId, uint32_t> path_sequence_;
  uint16_t command_seq_ = 0;
  LinkCounters counters_;
};

}  // namespace muitare::server
