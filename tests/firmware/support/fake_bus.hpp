// Test doubles for the agent: a two-ended in-memory CAN link (fixed ring buffers, no heap, so the
// allocation test can run through it), a recording drive, and a minimal server that speaks the
// protocol (ISO-TP endpoint, keyframe chunk and keyframe stream decoding, path and control sending).
#pragma once

#include <cstring>
#include <vector>

#include "firmware/core/ports.hpp"
#include "shared/can/can_port.hpp"
#include "shared/core/ring_buffer.hpp"
#include "shared/protocol/isotp.hpp"
#include "shared/protocol/keyframe_codec.hpp"
#include "shared/protocol/keyframe_stream.hpp"
#include "shared/protocol/messages.hpp"
#include "shared/protocol/path_codec.hpp"

namespace muitare::firmware::testing {

using Queue = RingBuffer<can::Frame, 8192>;

class QueuePort : public can::Port {
 public:
  QueuePort(Queue& out, Queue& in) : out_(out), in_(in) {}
  can::SendResult send(const can::Frame& f, TimeUs) override {
    if (refuse_sends) {
      ++c_.tx_overflows;
      return can::SendResult::kNoSpace;
    }
    if (out_.push(f) != Status::kOk) {
      ++c_.tx_overflows;
      return can::SendResult::kNoSpace;
    }
    ++c_.tx_frames;
    return can::SendResult::kSent;
  }
  can::ReceiveResult receive(can::Frame& f, TimeUs* ts) override {
    if (in_.pop(f) != Status::kOk) return can::ReceiveResult::kEmpty;
    if (ts) *ts = 0;
    ++c_.rx_frames;
    return can::ReceiveResult::kFrame;
  }
  const can::PortCounters& counters() const override { return c_; }
  bool refuse_sends = false;

 private:
  Queue& out_;
  Queue& in_;
  can::PortCounters c_;
};

struct Link {
  Queue to_server, to_agent;
  QueuePort agent_port{to_server, to_agent};
  QueuePort server_port{to_agent, to_server};
};

struct RecordingDrive : Drive {
  void command(float v, float w) override {
    last_v = v;
    last_w = w;
    ++count;
  }
  float last_v = 0, last_w = 0;
  uint32_t count = 0;
};

// The server end: answers ISO-TP, collects keyframe chunks (ISO-TP messages, or stream frames: a head
// is chunk 0 without points, a data frame chunk i with its head's pose), heartbeats and acks.
class FakeServer {
 public:
  explicit FakeServer(can::Port& port, bool fd = true) : port_(port), iso_(0, config(fd)) {}

  static protocol::isotp::Config config(bool fd) {
    protocol::isotp::Config c;
    c.tx_dl = fd ? 64 : 8;
    c.brs = fd;
    return c;
  }

  void pump(TimeUs now) {
    can::Frame f;
    while (port_.receive(f, nullptr) == can::ReceiveResult::kFrame) {
      if (iso_.on_frame(f, now)) continue;
      protocol::CanId id;
      if (protocol::decode_id(f, id) != Status::kOk) continue;
      if (id.type == protocol::MsgType::kHeartbeat) {
        protocol::Heartbeat hb;
        if (protocol::decode(f, hb) == Status::kOk) {
          heartbeats.push_back(hb);
          // Answering heartbeats keeps the agent's watchdog fed even when nothing else is said.
          if (ack_heartbeats) {
            protocol::Ack a;
            a.acked_type = protocol::MsgType::kHeartbeat;
            port_.send(protocol::encode(a, protocol::kServerNode, id.src), 0);
          }
        }
      } else if (id.type == protocol::MsgType::kOdometryPose) {
        protocol::OdometryPose pose;
        if (protocol::decode(f, pose) == Status::kOk) poses.push_back(pose);
      } else if (id.type == protocol::MsgType::kAck) {
        protocol::Ack a;
        if (protocol::decode(f, a) == Status::kOk) acks.push_back(a);
      } else if (id.type == protocol::MsgType::kPathEvent) {
        protocol::PathEvent e;
        if (protocol::decode(f, e) == Status::kOk) path_events.push_back(e);
      } else if (id.type == protocol::MsgType::kKeyframeHead || id.type == protocol::MsgType::kKeyframeData) {
        add_stream_frame(f);
      }
    }
    iso_.step(now, port_);
    protocol::isotp::RxMessage m;
    while (iso_.next_message(m)) {
      protocol::KeyframeChunkView v;
      if (protocol::decode_keyframe_chunk(m.data, m.size, v) == Status::kOk) {
        Chunk c;
        c.header = v.header;
        c.bytes = m.size;
        c.points.resize(v.point_count);
        v.copy_points(c.points.data(), c.points.size());
        chunks.push_back(c);
      } else {
        ++bad_messages;
      }
      iso_.release(m.peer);
    }
  }

  Status send_path(const protocol::Path& p, TimeUs now) {
    static uint8_t buf[protocol::kMaxPathBytes];
    const Result<size_t> n = protocol::encode_path(p, buf, sizeof buf);
    if (!n.ok()) return n.status();
    return send_raw(p.agent, buf, *n, now);
  }
  Status send_raw(uint8_t agent, const uint8_t* data, size_t n, TimeUs now) {
    const Status st = iso_.send(agent, data, n, now);
    iso_.step(now, port_);
    return st;
  }
  void send_control(protocol::Command cmd, uint8_t agent, uint16_t session, uint16_t seq) {
    protocol::ControlCommand c;
    c.command = cmd;
    c.session = session;
    c.seq = seq;
    port_.send(protocol::encode(c, protocol::kServerNode, agent), 0);
  }

  struct Chunk {
    protocol::KeyframeChunkHeader header;
    size_t bytes = 0;
    std::vector<Vec3f> points;
  };
  std::vector<Chunk> chunks;
  uint32_t stream_frames = 0;        // keyframe stream frames among `chunks`
  uint32_t stream_orphan_frames = 0;  // data frames whose head had not come (not in `chunks`)
  std::vector<protocol::Heartbeat> heartbeats;
  std::vector<protocol::Ack> acks;
  std::vector<protocol::PathEvent> path_events;
  std::vector<protocol::OdometryPose> poses;
  uint32_t bad_messages = 0;
  bool ack_heartbeats = true;

 private:
  void add_stream_frame(const can::Frame& f) {
    protocol::KeyframeStreamFrame m;
    if (protocol::decode_keyframe_stream(f, m) != Status::kOk) {
      ++bad_messages;
      return;
    }
    Chunk c;
    c.header = m.chunk.header;
    c.bytes = f.len;
    if (!m.head) {
      const protocol::KeyframeChunkHeader* head = nullptr;
      for (const protocol::KeyframeChunkHeader& h : heads_)
        if (h.agent == c.header.agent && h.session == c.header.session && h.keyframe_id == c.header.keyframe_id) head = &h;
      if (head == nullptr) {
        ++stream_orphan_frames;
        return;
      }
      c.header = *head;
      c.header.chunk_index = m.chunk.header.chunk_index;
      c.points.resize(m.chunk.point_count);
      m.chunk.copy_points(c.points.data(), c.points.size());
    } else {
      heads_.push_back(m.chunk.header);
    }
    ++stream_frames;
    chunks.push_back(std::move(c));
  }

  can::Port& port_;
  protocol::isotp::Endpoint<4, 8192> iso_;
  std::vector<protocol::KeyframeChunkHeader> heads_;
};

}  // namespace muitare::firmware::testing
