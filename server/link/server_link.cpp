#include "server/link/server_link.hpp"

#include <algorithm>
#include <vector>

#include "shared/protocol/keyframe_codec.hpp"
#include "shared/protocol/payload_kind.hpp"

namespace muitare::server {

namespace proto = muitare::protocol;

ServerLink::ServerLink(can::Port& port, const LinkConfig& config)
    : port_(port),
      config_(config),
      endpoint_(std::make_unique<proto::isotp::Endpoint<proto::kMaxAgents, 16384, proto::kMaxPathBytes>>(
          proto::kServerNode, config.isotp)),
      registry_(config.agent_timeout_s),
      assembler_(config.keyframe_timeout_s, config.agent_keyframes_held) {}

void ServerLink::poll(TimeUs now) {
  const double now_s = static_cast<double>(now) * 1e-6;
  can::Frame f;
  TimeUs stamp = 0;
  while (port_.receive(f, &stamp) == can::ReceiveResult::kFrame) handle_frame(f, now);
  send_stream_acks(now);

  endpoint_->step(now, port_);
  proto::isotp::RxMessage msg;
  while (endpoint_->next_message(msg)) {
    if (proto::is_agent(msg.peer)) handle_payload(msg.peer, msg.data, msg.size, now);
    else ++counters_.unknown_sender;
    endpoint_->release(msg.peer);
  }
  proto::isotp::Event ev;
  while (endpoint_->poll_event(ev))
    if (ev.result != proto::isotp::NResult::kOk) ++counters_.isotp_failures;

  send_due_paths(now);
  endpoint_->step(now, port_);

  registry_.update(now_s);
  for (auto& k : assembler_.take_ready(now_s)) keyframes_.push_back(std::move(k));
}

// Paths wait until the agent's previous transfer is done; only the newest one per agent is kept, and
// it goes again while unacknowledged (PathDelivery: bounded re-sends, each copy its own sequence number).
void ServerLink::send_due_paths(TimeUs now) {
  const double now_s = static_cast<double>(now) * 1e-6;
  for (auto& [agent, delivery] : delivery_) {
    if (endpoint_->tx_busy(agent)) continue;
    if (!delivery.due(now_s)) continue;
    proto::Path& path = current_paths_[agent];
    path.sequence = ++path_sequence_[agent];  // every copy its own number (PathDelivery)
    std::vector<uint8_t> bytes(proto::kMaxPathBytes);
    auto n = proto::encode_path(path, bytes.data(), bytes.size());
    if (n.ok() && endpoint_->send(agent, bytes.data(), *n, now) == Status::kOk) ++counters_.paths_sent;
    else ++counters_.isotp_failures;
    delivery.on_sent(path.sequence, now_s);  // a failed start counts as a try too: no tight retry loop
  }
}

void ServerLink::handle_frame(const can::Frame& f, TimeUs now) {
  ++counters_.frames_in;
  proto::CanId id;
  if (proto::decode_id(f, id) != Status::kOk) {
    ++counters_.frames_foreign;
    return;
  }
  if (id.type == proto::MsgType::kIsoTpPhysical) {
    if (!endpoint_->on_frame(f, now)) ++counters_.frames_foreign;
    return;
  }
  if (id.dst != proto::kServerNode && id.dst != proto::kBroadcast) {
    ++counters_.frames_foreign;  // agent <-> drive traffic and the like
    return;
  }
  const double now_s = static_cast<double>(now) * 1e-6;
  switch (id.type) {
    case proto::MsgType::kHeartbeat: {
      proto::Heartbeat hb;
      if (!proto::is_agent(id.src)) ++counters_.unknown_sender;
      else if (proto::decode(f, hb) != Status::kOk) ++counters_.decode_errors;
      else {
        registry_.on_heartbeat(id.src, hb, now_s);
        // The acknowledgement is the agent's proof that the server is alive (its watchdog).
        proto::Ack ack;
        ack.acked_type = proto::MsgType::kHeartbeat;
        ack.seq = hb.counter;
        ack.detail = hb.session;
        if (port_.send(proto::encode(ack, proto::kServerNode, id.src), now) == can::SendResult::kSent) ++counters_.acks_sent;
      }
      break;
    }
    case proto::MsgType::kOdometryPose: {
      proto::OdometryPose pose;
      if (!proto::is_agent(id.src)) ++counters_.unknown_sender;
      else if (proto::decode(f, pose) != Status::kOk) ++counters_.decode_errors;
      else registry_.on_pose(id.src, pose, now_s);
      break;
    }
    case proto::MsgType::kAck: {
      proto::Ack ack;
      if (proto::decode(f, ack) != Status::kOk) {
        ++counters_.decode_errors;
        break;
      }
      ++counters_.acks_received;
      if (!proto::is_agent(id.src)) ++counters_.unknown_sender;
      else if (ack.acked_type == proto::MsgType::kIsoTpPhysical) {
        // A path's answer: detail carries the full 32-bit sequence (seq only its low 16 bits).
        auto it = delivery_.find(id.src);
        if (it != delivery_.end()) it->second.on_ack(ack.detail, ack.code);
      } else if (ack.acked_type == proto::MsgType::kControlCommand) {
        ++counters_.command_acks;
      }
      break;
    }
    case proto::MsgType::kPathEvent: {
      proto::PathEvent ev;
      if (!proto::is_agent(id.src)) ++counters_.unknown_sender;
      else if (proto::decode(f, ev) != Status::kOk) ++counters_.decode_errors;
      else if (ev.event == proto::PathEventKind::kBlocked) {
        ++counters_.paths_blocked;
        // At most one waiting per agent: a flood of copies between two steps is one event.
        const bool waiting = std::any_of(blocked_paths_.begin(), blocked_paths_.end(),
                                         [&](const PathBlocked& b) { return b.agent == id.src; });
        if (!waiting) blocked_paths_.push_back({id.src, ev.session, ev.sequence, ev.reasons, ev.backoffs, now_s});
      }
      break;
    }
    case proto::MsgType::kKeyframeHead:
    case proto::MsgType::kKeyframeData:
      if (!proto::is_agent(id.src)) {
        ++counters_.unknown_sender;
        break;
      }
      stream_.add(f, [&](const proto::KeyframeChunkView& chunk) {
        const auto receipt = assembler_.add(chunk, now_s);
        if (!receipt || !config_.acknowledge_chunks) return;
        stream_acks_[{receipt->agent, receipt->session, receipt->keyframe_id, receipt->window}] = receipt->done;
      });
      break;
    default:
      ++counters_.frames_foreign;
  }
}

void ServerLink::send_keyframe_ack(const ChunkReceipt& receipt, TimeUs now) {
  proto::KeyframeAck ack;
  ack.session = receipt.session;
  ack.keyframe_id = receipt.keyframe_id;
  ack.window = receipt.window;
  ack.done = receipt.done;
  if (port_.send(proto::encode(ack, proto::kServerNode, receipt.agent), now) == can::SendResult::kSent)
    ++counters_.keyframe_acks_sent;
}

void ServerLink::send_stream_acks(TimeUs now) {
  for (const auto& [key, done] : stream_acks_) {
    const auto& [agent, session, keyframe_id, window] = key;
    send_keyframe_ack(ChunkReceipt{agent, session, keyframe_id, window, done}, now);
  }
  stream_acks_.clear();
}

void ServerLink::handle_payload(AgentId agent, const uint8_t* data, size_t len, TimeUs now) {
  const double now_s = static_cast<double>(now) * 1e-6;
  proto::PayloadKind kind;
  if (!proto::peek_payload_kind(data, len, &kind) || kind != proto::PayloadKind::kKeyframeChunk) {
    ++counters_.decode_errors;
    return;
  }
  proto::KeyframeChunkView view;
  if (proto::decode_keyframe_chunk(data, len, view) != Status::kOk || view.header.agent != agent) {
    ++counters_.decode_errors;
    return;
  }
  const auto receipt = assembler_.add(view, now_s);
  if (receipt && config_.acknowledge_chunks) send_keyframe_ack(*receipt, now);
}

void ServerLink::send_path(AgentId agent, proto::Path path) {
  path.agent = agent;
  auto [it, fresh] = delivery_.try_emplace(agent, config_.path_delivery);
  if (!fresh && it->second.waiting_to_go()) ++counters_.paths_replaced;  // the previous one never went out
  it->second.on_new();
  current_paths_[agent] = path;
}

PathDeliveryCounters ServerLink::path_delivery() const {
  PathDeliveryCounters sum;
  for (const auto& [agent, d] : delivery_) {
    const auto& c = d.counters();
    sum.acked += c.acked;
    sum.refused += c.refused;
    sum.resends += c.resends;
    sum.unacknowledged += c.unacknowledged;
    sum.stale_acks += c.stale_acks;
    sum.duplicate_acks += c.duplicate_acks;
  }
  return sum;
}

const PathDelivery* ServerLink::path_delivery_of(AgentId agent) const {
  auto it = delivery_.find(agent);
  return it == delivery_.end() ? nullptr : &it->second;
}

void ServerLink::send_command(AgentId agent, proto::Command command, TimeUs now) {
  proto::ControlCommand c;
  c.command = command;
  const auto* rec = registry_.find(agent);
  c.session = rec ? rec->session : 0;
  c.seq = ++command_seq_;
  can::Frame f = proto::encode(c, proto::kServerNode, agent);
  if (port_.send(f, now) == can::SendResult::kSent) ++counters_.commands_sent;
}

}  // namespace muitare::server
