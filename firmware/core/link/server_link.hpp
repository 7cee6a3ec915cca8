// The agent's side of the CAN protocol (shared/protocol): ISO-TP endpoint to the server (node 0),
// control commands in, paths in, keyframe chunks out, heartbeat and acks out. It parses and counts;
// the Agent decides what to do with what arrived (LinkInbox). Everything bad is counted here and
// never reaches the Agent: frames not for us, undecodable frames, paths that fail the codec.
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/config.hpp"
#include "firmware/core/agent_config.hpp"
#include "firmware/core/agent_counters.hpp"
#include "firmware/core/keyframe/keyframe_record.hpp"
#include "shared/can/can_port.hpp"
#include "shared/core/fixed_vector.hpp"
#include "shared/protocol/isotp.hpp"
#include "shared/protocol/messages.hpp"
#include "shared/protocol/path_codec.hpp"

namespace muitare::firmware {

// What one receive() call brought in.
struct LinkInbox {
  bool server_heard = false;  // a frame from node 0 for us (or broadcast) arrived
  FixedVector<protocol::ControlCommand, 4> commands;  // decoded, addressed to us or broadcast
  FixedVector<protocol::KeyframeAck, 8> keyframe_acks;  // decoded, for us (any session: the agent checks)
  uint32_t keyframe_acks_dropped = 0;  // more than 8 in one poll
  const protocol::Path* path = nullptr;  // a decoded path for this agent (any session), valid until
                                         // the next receive(); malformed ones are counted, not shown
  uint32_t bad_messages = 0;  // ISO-TP messages that did not decode as a path for this agent
};

class ServerLink {
 public:
  ServerLink();
  // Binds the node id and frame format; kInvalidArgument for a node outside 1..kMaxAgents.
  Status configure(const AgentConfig& cfg);

  // Reads at most kMaxFramesPerPoll frames (a flood cannot starve the other tasks), feeds ISO-TP,
  // runs its timers (sends owed flow control / consecutive frames) and decodes a completed path.
  void receive(can::Port& port, TimeUs now, LinkInbox& inbox, LinkCounters& c);
  // Progresses the ISO-TP transmit side (also done by receive()).
  void transmit(can::Port& port, TimeUs now, LinkCounters& c);

  // True when a new keyframe chunk can start now.
  bool chunk_slot_free() const { return !isotp_.tx_busy(protocol::kServerNode); }
  // Encodes chunk `index` of `kf` and starts its ISO-TP transfer. Returns the message size in bytes
  // (the cost the bandwidth budget is charged) or the failure.
  Result<size_t> send_keyframe_chunk(const KeyframeRecord& kf, uint16_t index, TimeUs now);
  // A stream keyframe (kf.stream): puts chunk `index` on the bus as one CAN FD frame (the head for 0,
  // else up to 9 points). Returns the frame's payload size (the budget's cost), kBusy when the port
  // refused it (nothing sent: the chunk stays due), or the encoder's failure.
  Result<size_t> send_keyframe_frame(can::Port& port, const KeyframeRecord& kf, uint16_t index, LinkCounters& c);
  // Size the next send_keyframe_chunk() / send_keyframe_frame() would take, for the token bucket check.
  static size_t chunk_bytes(const KeyframeRecord& kf, uint16_t index);

  void send_heartbeat(can::Port& port, const protocol::Heartbeat& hb, TimeUs now, LinkCounters& c);
  void send_pose(can::Port& port, const protocol::OdometryPose& pose, LinkCounters& c);
  void send_ack(can::Port& port, const protocol::Ack& ack, TimeUs now, LinkCounters& c);
  // False when the port refused the frame (counted in tx_failures too).
  bool send_path_event(can::Port& port, const protocol::PathEvent& ev, LinkCounters& c);

  const protocol::isotp::Counters& isotp_counters() const { return isotp_.counters(); }
  uint8_t node() const { return node_; }

  static constexpr size_t kMaxFramesPerPoll = 64;

 private:
  void send_single(can::Port& port, const can::Frame& f, LinkCounters& c);
  // The header of chunk `index` of `kf` as this agent sends it (an ISO-TP chunk's or the stream's head).
  protocol::KeyframeChunkHeader chunk_header(const KeyframeRecord& kf, uint16_t index) const;
  void drain_events(LinkCounters& c);

  uint8_t node_ = 1;
  uint16_t session_ = 1;
  protocol::isotp::Config isotp_cfg_{};
  protocol::isotp::Endpoint<1, config::kIsoTpRxBytes, config::kIsoTpTxBytes> isotp_;
  protocol::Path path_[2] = {};  // decode targets (the protocol's full-size path), alternating
  uint8_t chunk_buf_[config::kIsoTpTxBytes];  // encoded chunk, copied by ISO-TP into its own buffer
  Vec3f chunk_points_[config::kPointsPerChunk];
};

}  // namespace muitare::firmware
