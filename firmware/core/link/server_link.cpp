#include "firmware/core/link/server_link.hpp"

#include <new>

#include "shared/protocol/keyframe_codec.hpp"
#include "shared/protocol/keyframe_stream.hpp"
#include "shared/protocol/payload_kind.hpp"

namespace muitare::firmware {

static_assert(config::kIsoTpRxBytes >= protocol::kMaxPathBytes, "every valid path must fit the ISO-TP buffer");
static_assert(config::kIsoTpTxBytes >= protocol::keyframe_chunk_bytes(config::kPointsPerChunk),
              "a full keyframe chunk must fit the ISO-TP buffer");
static_assert(config::kPointsPerChunk <= protocol::kMaxPointsPerChunk, "chunk larger than the protocol allows");
static_assert(config::kMaxKeyframePoints <= config::kPointsPerChunk * protocol::kMaxChunksPerKeyframe,
              "keyframe needs more chunks than the protocol allows");
static_assert(protocol::keyframe_stream_chunks_for(config::kMaxKeyframePoints) <= protocol::kMaxChunksPerKeyframe,
              "a stream keyframe needs more frames than the protocol allows");

ServerLink::ServerLink() : isotp_(1, protocol::isotp::Config{}) {}

Status ServerLink::configure(const AgentConfig& cfg) {
  if (!protocol::is_agent(cfg.node_id) || cfg.session == 0) return Status::kInvalidArgument;
  node_ = cfg.node_id;
  session_ = cfg.session;
  isotp_cfg_ = protocol::isotp::Config{};
  isotp_cfg_.tx_dl = cfg.link.can_fd ? 64 : 8;
  isotp_cfg_.brs = cfg.link.can_fd;
  isotp_cfg_.n_bs_us = cfg.link.isotp_n_bs_us;
  // The endpoint binds its node id at construction; rebuilding it in place resets every transfer
  // (no heap: the storage is this member).
  isotp_.~Endpoint();
  new (&isotp_) decltype(isotp_)(node_, isotp_cfg_);
  return Status::kOk;
}

void ServerLink::send_single(can::Port& port, const can::Frame& f, LinkCounters& c) {
  // Single-frame messages are try-once: a full queue drops them (counted); the next period resends.
  if (port.send(f, 0) == can::SendResult::kSent)
    ++c.frames_tx;
  else
    ++c.tx_failures;
}

void ServerLink::drain_events(LinkCounters& c) {
  protocol::isotp::Event ev;
  while (isotp_.poll_event(ev))
    if (ev.result != protocol::isotp::NResult::kOk) ++c.isotp_errors;
}

void ServerLink::receive(can::Port& port, TimeUs now, LinkInbox& inbox, LinkCounters& c) {
  inbox.server_heard = false;
  inbox.commands.clear();
  inbox.keyframe_acks.clear();
  inbox.keyframe_acks_dropped = 0;
  inbox.path = nullptr;
  inbox.bad_messages = 0;
  can::Frame f;
  for (size_t i = 0; i < kMaxFramesPerPoll; ++i) {
    const can::ReceiveResult r = port.receive(f, nullptr);
    if (r != can::ReceiveResult::kFrame) break;
    ++c.frames_rx;
    protocol::CanId id;
    if (protocol::decode_id(f, id) != Status::kOk) {
      ++c.frames_rx_malformed;
      continue;
    }
    const bool for_us = id.dst == node_ || id.dst == protocol::kBroadcast;
    if (!for_us || id.src != protocol::kServerNode) {
      ++c.frames_rx_ignored;
      continue;
    }
    inbox.server_heard = true;
    if (id.type == protocol::MsgType::kIsoTpPhysical) {
      if (!isotp_.on_frame(f, now)) ++c.frames_rx_ignored;
      continue;
    }
    if (id.type == protocol::MsgType::kControlCommand) {
      protocol::ControlCommand cmd;
      if (protocol::decode(f, cmd) != Status::kOk) {
        ++c.frames_rx_malformed;
        continue;
      }
      if (inbox.commands.push_back(cmd) != Status::kOk) ++c.frames_rx_ignored;  // > 4 in one poll
      continue;
    }
    if (id.type == protocol::MsgType::kKeyframeAck) {
      protocol::KeyframeAck ack;
      if (protocol::decode(f, ack) != Status::kOk) {
        ++c.frames_rx_malformed;
        continue;
      }
      if (inbox.keyframe_acks.push_back(ack) != Status::kOk) ++inbox.keyframe_acks_dropped;
      continue;
    }
    ++c.frames_rx_ignored;  // acks and anything else the agent does not act on
  }
  isotp_.step(now, port);
  drain_events(c);
  protocol::isotp::RxMessage msg;
  while (isotp_.next_message(msg)) {
    protocol::PayloadKind kind;
    // Decode into the spare buffer so a bad message never overwrites a good path of this poll.
    protocol::Path& target = path_[inbox.path == &path_[0] ? 1 : 0];
    if (msg.peer == protocol::kServerNode && protocol::peek_payload_kind(msg.data, msg.size, &kind) &&
        kind == protocol::PayloadKind::kPath && protocol::decode_path(msg.data, msg.size, target) == Status::kOk &&
        target.agent == node_) {
      inbox.path = &target;  // the latest complete path wins within one poll
    } else {
      ++inbox.bad_messages;
      ++c.frames_rx_malformed;  // counted here and by the agent as a rejected path; a good path seen earlier in this poll still stands
    }
    isotp_.release(msg.peer);
  }
}

void ServerLink::transmit(can::Port& port, TimeUs now, LinkCounters& c) {
  isotp_.step(now, port);
  drain_events(c);
}

protocol::KeyframeChunkHeader ServerLink::chunk_header(const KeyframeRecord& kf, uint16_t index) const {
  protocol::KeyframeChunkHeader h;
  h.agent = node_;
  h.session = session_;
  h.keyframe_id = kf.id;
  h.chunk_index = index;
  h.chunk_count = kf.chunk_count();
  h.stamp_us = kf.stamp_us;
  h.T_A_S = kf.T_A_S;
  return h;
}

size_t ServerLink::chunk_bytes(const KeyframeRecord& kf, uint16_t index) {
  if (kf.stream) return protocol::kStreamFrameBytes;
  const size_t per = kf.points_per_chunk;
  const size_t first = static_cast<size_t>(index) * per;
  const size_t n = first >= kf.count ? 0 : (kf.count - first < per ? kf.count - first : per);
  return protocol::keyframe_chunk_bytes(n);
}

Result<size_t> ServerLink::send_keyframe_chunk(const KeyframeRecord& kf, uint16_t index, TimeUs now) {
  const size_t per = kf.points_per_chunk <= config::kPointsPerChunk ? kf.points_per_chunk : config::kPointsPerChunk;
  const size_t first = static_cast<size_t>(index) * per;
  size_t n = 0;
  for (size_t i = first; i < kf.count && n < per; ++i, ++n) {
    const QuantizedPoint& q = kf.points[i];
    chunk_points_[n] = Vec3f{dequantize_axis(q.x), dequantize_axis(q.y), dequantize_axis(q.z)};
  }
  const Result<size_t> enc =
      protocol::encode_keyframe_chunk(chunk_header(kf, index), chunk_points_, n, chunk_buf_, sizeof chunk_buf_);
  if (!enc.ok()) return enc.status();
  const Status st = isotp_.send(protocol::kServerNode, chunk_buf_, *enc, now);
  if (st != Status::kOk) return st;
  return *enc;
}

Result<size_t> ServerLink::send_keyframe_frame(can::Port& port, const KeyframeRecord& kf, uint16_t index,
                                               LinkCounters& c) {
  Result<can::Frame> f = Status::kInvalidArgument;
  if (index == 0) {
    f = protocol::encode_keyframe_head(chunk_header(kf, 0), kf.count);
  } else {
    const size_t first = static_cast<size_t>(index - 1) * protocol::kStreamPointsPerFrame;
    if (first >= kf.count) return Status::kInvalidArgument;
    const size_t n = kf.count - first < protocol::kStreamPointsPerFrame ? kf.count - first : protocol::kStreamPointsPerFrame;
    int16_t xyz[3 * protocol::kStreamPointsPerFrame];
    for (size_t i = 0; i < n; ++i) {
      const QuantizedPoint& q = kf.points[first + i];
      xyz[3 * i] = q.x;
      xyz[3 * i + 1] = q.y;
      xyz[3 * i + 2] = q.z;
    }
    f = protocol::encode_keyframe_data(node_, session_, kf.id, index, xyz, n);
  }
  if (!f.ok()) return f.status();
  if (port.send(*f, 0) != can::SendResult::kSent) {
    ++c.tx_failures;
    return Status::kBusy;
  }
  ++c.frames_tx;
  return size_t{protocol::kStreamFrameBytes};
}

void ServerLink::send_heartbeat(can::Port& port, const protocol::Heartbeat& hb, TimeUs, LinkCounters& c) {
  send_single(port, protocol::encode(hb, node_, protocol::kServerNode), c);
  ++c.heartbeats_sent;
}

void ServerLink::send_pose(can::Port& port, const protocol::OdometryPose& pose, LinkCounters& c) {
  send_single(port, protocol::encode(pose, node_, protocol::kServerNode), c);
  ++c.poses_sent;
}

void ServerLink::send_ack(can::Port& port, const protocol::Ack& ack, TimeUs, LinkCounters& c) {
  send_single(port, protocol::encode(ack, node_, protocol::kServerNode), c);
}

bool ServerLink::send_path_event(can::Port& port, const protocol::PathEvent& ev, LinkCounters& c) {
  const uint32_t failures = c.tx_failures;
  send_single(port, protocol::encode(ev, node_, protocol::kServerNode), c);
  return c.tx_failures == failures;
}

}  // namespace muitare::firmware
