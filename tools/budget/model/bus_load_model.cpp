#include "tools/budget/model/bus_load_model.hpp"

#include <cmath>
#include <cstdlib>
#include <memory>
#include <vector>

#include "shared/protocol/isotp.hpp"
#include "shared/protocol/keyframe_codec.hpp"
#include "shared/protocol/messages.hpp"
#include "shared/protocol/path_codec.hpp"

namespace muitare::budget {
namespace {

namespace proto = protocol;
namespace isotp = protocol::isotp;

// A lossless wire between two endpoints: whatever one side sends, the other receives.
class CapturePort final : public can::Port {
 public:
  can::SendResult send(const can::Frame& f, TimeUs) override {
    sent_.push_back(f);
    ++counters_.tx_frames;
    return can::SendResult::kSent;
  }
  can::ReceiveResult receive(can::Frame&, TimeUs*) override { return can::ReceiveResult::kEmpty; }
  const can::PortCounters& counters() const override { return counters_; }
  std::vector<can::Frame> take() {
    std::vector<can::Frame> out;
    out.swap(sent_);
    return out;
  }

 private:
  std::vector<can::Frame> sent_;
  can::PortCounters counters_;
};

using Ep = isotp::Endpoint<1, 4096>;

// Every frame (data and flow control, both directions) of one ISO-TP message from `from` to `to`.
std::vector<can::Frame> transfer(Ep& from, Ep& to, const uint8_t* data, size_t len) {
  std::vector<can::Frame> all;
  CapturePort port;
  TimeUs now = 0;
  if (from.send(to.self(), data, len, now) != Status::kOk) return all;
  for (int guard = 0; guard < 100000; ++guard) {
    from.step(now, port);
    to.step(now, port);
    for (const can::Frame& f : port.take()) {
      all.push_back(f);
      from.on_frame(f, now);
      to.on_frame(f, now);
    }
    isotp::RxMessage m;
    if (to.next_message(m)) {
      to.release(m.peer);
      break;
    }
    now += 10;
  }
  return all;
}

uint64_t duration_ns(const std::vector<can::Frame>& frames, const BusTrafficConfig& cfg) {
  uint64_t ns = 0;
  for (const can::Frame& f : frames) ns += bus::frame_duration_ns(f, cfg.rates, cfg.stuffing);
  return ns;
}
uint64_t duration_ns(const can::Frame& f, const BusTrafficConfig& cfg) {
  return bus::frame_duration_ns(f, cfg.rates, cfg.stuffing);
}

AgentBusTime agent_bus_time(const BusTrafficConfig& cfg) {
  AgentBusTime t;
  isotp::Config ic;
  ic.tx_dl = cfg.classic ? 8 : 64;
  ic.brs = !cfg.classic;
  constexpr proto::NodeId kAgent = 1;
  auto agent = std::make_unique<Ep>(kAgent, ic);
  auto server = std::make_unique<Ep>(proto::kServerNode, ic);

  // One full keyframe chunk, as the firmware sends it (the token bucket charges its whole size).
  const size_t n_points = cfg.points_per_chunk < proto::kMaxPointsPerChunk ? cfg.points_per_chunk : proto::kMaxPointsPerChunk;
  std::vector<Vec3f> pts(n_points);
  for (size_t i = 0; i < n_points; ++i)
    pts[i] = Vec3f{static_cast<float>(i % 97) * 0.37f - 15.0f, static_cast<float>(i % 89) * 0.29f - 12.0f, 0.5f};
  std::vector<uint8_t> chunk(proto::keyframe_chunk_bytes(n_points));
  proto::KeyframeChunkHeader h;
  h.agent = kAgent;
  h.session = 1;
  h.keyframe_id = 1;
  const auto enc = proto::encode_keyframe_chunk(h, pts.data(), n_points, chunk.data(), chunk.size());
  if (!enc.ok()) std::abort();  // a fixed, valid input: failing here is a programming error
  const auto kf_frames = transfer(*agent, *server, chunk.data(), *enc);
  t.chunk_bytes = static_cast<uint32_t>(*enc);
  t.frames_per_chunk = static_cast<uint32_t>(kf_frames.size());
  // The server answers every chunk with a KeyframeAck (one classic-size frame, docs/faults.md): part of
  // the chunk's cost on the bus, though it travels the other way.
  proto::KeyframeAck kf_ack;
  kf_ack.session = 1;
  kf_ack.keyframe_id = 1;
  kf_ack.done = 1;
  t.keyframe_ns_per_chunk = duration_ns(kf_frames, cfg) + duration_ns(proto::encode(kf_ack, proto::kServerNode, kAgent), cfg);
  t.keyframe_ns = static_cast<double>(cfg.keyframe_bytes_per_s) / static_cast<double>(t.chunk_bytes) *
                  static_cast<double>(t.keyframe_ns_per_chunk);

  proto::OdometryPose pose{12.5f, -3.25f, 0.5f, 1.0f, 1234};
  t.pose_ns = cfg.pose_hz * static_cast<double>(duration_ns(proto::encode(pose, kAgent, proto::kServerNode), cfg));

  proto::Heartbeat hb;
  hb.state = proto::AgentState::kExploring;
  hb.session = 1;
  proto::Ack hb_ack;
  hb_ack.acked_type = proto::MsgType::kHeartbeat;
  t.heartbeat_ns = cfg.heartbeat_hz * static_cast<double>(duration_ns(proto::encode(hb, kAgent, proto::kServerNode), cfg) +
                                                          duration_ns(proto::encode(hb_ack, proto::kServerNode, kAgent), cfg));

  static proto::Path path;  // 2.6 KB: static rather than on the stack
  path.agent = kAgent;
  path.session = 1;
  path.sequence = 1;
  path.waypoint_count = static_cast<uint16_t>(cfg.path_waypoints < proto::kMaxWaypoints ? cfg.path_waypoints : proto::kMaxWaypoints);
  for (uint16_t i = 0; i < path.waypoint_count; ++i) path.waypoints[i] = {0.5f * i, 0.25f * i, 0, 1500};
  std::vector<uint8_t> path_bytes(proto::kMaxPathBytes);
  const auto penc = proto::encode_path(path, path_bytes.data(), path_bytes.size());
  if (!penc.ok()) std::abort();
  const auto path_frames = transfer(*server, *agent, path_bytes.data(), *penc);
  proto::Ack path_ack;
  path_ack.acked_type = proto::MsgType::kIsoTpPhysical;
  path_ack.seq = 1;
  t.path_ns = cfg.path_hz * static_cast<double>(duration_ns(path_frames, cfg) +
                                                duration_ns(proto::encode(path_ack, kAgent, proto::kServerNode), cfg));
  return t;
}

}  // namespace

BusLoad bus_load(const BusTrafficConfig& cfg, int agents) {
  BusLoad r;
  r.per_agent = agent_bus_time(cfg);
  r.load_percent = agents <= 0 ? 0.0 : 100.0 * agents * r.per_agent.total_ns() / 1e9;
  return r;
}

int max_agents_within(const BusTrafficConfig& cfg, double limit_percent) {
  const double per_agent = bus_load(cfg, 1).load_percent;
  if (!(per_agent > 0)) return 0;
  const double n = std::floor(limit_percent / per_agent + 1e-9);
  return n < 0 ? 0 : static_cast<int>(n);
}

}  // namespace muitare::budget
