#include "firmware/golden/golden_scenario.hpp"

#include "firmware/core/fw_math.hpp"
#include "firmware/golden/line_writer.hpp"
#include "shared/protocol/keyframe_codec.hpp"
#include "shared/protocol/messages.hpp"
#include "shared/protocol/path_codec.hpp"

namespace muitare::firmware::golden {
namespace {

constexpr uint8_t kAgentNode = 1;
constexpr uint16_t kSession = 0x1234;

protocol::isotp::Config server_isotp_config() {
  protocol::isotp::Config c;
  c.tx_dl = 64;
  return c;
}

uint32_t fnv(uint32_t h, const void* data, size_t n) {
  const auto* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 16777619u;
  return h;
}

}  // namespace

can::SendResult GoldenScenario::End::send(const can::Frame& f, TimeUs) {
  if (out_.push(f) != Status::kOk) {
    ++c_.tx_overflows;
    return can::SendResult::kNoSpace;
  }
  ++c_.tx_frames;
  if (record) {
    ++digest_count;
    digest = fnv(digest, &f.can_id, sizeof f.can_id);
    digest = fnv(digest, &f.len, 1);
    digest = fnv(digest, f.data, f.len);
  }
  return can::SendResult::kSent;
}

can::ReceiveResult GoldenScenario::End::receive(can::Frame& f, TimeUs* ts) {
  if (in_.pop(f) != Status::kOk) return can::ReceiveResult::kEmpty;
  if (ts != nullptr) *ts = 0;
  ++c_.rx_frames;
  return can::ReceiveResult::kFrame;
}

void GoldenScenario::RecordingDrive::command(float fv, float fw) {
  v = fv;
  w = fw;
  ++count;
  digest = fnv(digest, &fv, 4);
  digest = fnv(digest, &fw, 4);
}

GoldenScenario::GoldenScenario(TickSource* ticks)
    : ticks_(ticks), agent_(agent_end_, drive_, ticks), server_iso_(protocol::kServerNode, server_isotp_config()) {
  agent_end_.record = true;
}

// Scan points of a 16 x 16 m room with a 3 m ceiling seen from the robot's pose, with noise and
// hostile returns mixed in (NaN, self hits, far outliers).
void GoldenScenario::make_chunk(uint32_t scan, uint32_t first, uint32_t n) {
  for (uint32_t k = 0; k < n; ++k) {
    const uint32_t idx = first + k;
    LidarPoint& p = chunk_[k];
    const float a = static_cast<float>((idx * 2654435761u + scan * 40503u) >> 8) * (fmath::kTwoPi / 16777216.0f);
    const uint8_t ring = static_cast<uint8_t>(idx % 16);
    const float tan_e = -0.26f + 0.035f * static_cast<float>(ring);
    float sa, ca, sw, cw;
    fmath::sincos(a, sa, ca);
    fmath::sincos(yaw_ + a, sw, cw);
    const float inf = 1e30f;
    const float tx = cw > 1e-6f ? (8.0f - x_) / cw : (cw < -1e-6f ? (-8.0f - x_) / cw : inf);
    const float ty = sw > 1e-6f ? (8.0f - y_) / sw : (sw < -1e-6f ? (-8.0f - y_) / sw : inf);
    float d = fmath::min(tx, ty);
    const float z = 0.5f + d * tan_e;
    if (z < 0.0f) d = 0.5f / -tan_e;               // ground
    if (z > 3.0f) d = 2.5f / tan_e;                // ceiling
    rng_ = rng_ * 1664525u + 1013904223u;
    const float nx = static_cast<float>(static_cast<int32_t>(rng_ >> 22) - 512) * 2e-5f;
    rng_ = rng_ * 1664525u + 1013904223u;
    const float ny = static_cast<float>(static_cast<int32_t>(rng_ >> 22) - 512) * 2e-5f;
    p.x = d * ca + nx;
    p.y = d * sa + ny;
    p.z = d * tan_e + nx;
    p.ring = ring;
    p.azimuth_cdeg = static_cast<uint16_t>(static_cast<uint32_t>(a * (18000.0f / fmath::kPi)) % 36000u);
    if (idx % 97 == 0) {
      uint32_t nan_bits = 0x7FC00000u;
      std::memcpy(&p.x, &nan_bits, 4);
    } else if (idx % 89 == 0) {
      p.x = -0.55f;  // on the robot's own mast / chassis (the self box)
      p.y = 0.1f;
      p.z = -0.3f;
    } else if (idx % 83 == 0) {
      p.x = 150.0f;
      p.y = 0.0f;
      p.z = 0.0f;
    }
  }
}

void GoldenScenario::server_step(TimeUs now, EmitFn emit) {
  can::Frame f;
  while (server_end_.receive(f, nullptr) == can::ReceiveResult::kFrame) {
    if (server_iso_.on_frame(f, now)) continue;
    protocol::CanId id;
    if (protocol::decode_id(f, id) == Status::kOk && id.type == protocol::MsgType::kHeartbeat) {
      protocol::Ack a;
      a.acked_type = protocol::MsgType::kHeartbeat;
      server_end_.send(protocol::encode(a, protocol::kServerNode, id.src), 0);
    }
  }
  server_iso_.step(now, server_end_);
  protocol::isotp::RxMessage m;
  while (server_iso_.next_message(m)) {
    protocol::KeyframeChunkView v;
    LineWriter l;
    if (protocol::decode_keyframe_chunk(m.data, m.size, v) == Status::kOk) {
      l.str("chunk kf=").dec(v.header.keyframe_id).str(" ").dec(v.header.chunk_index).str("/").dec(v.header.chunk_count);
      l.str(" points=").dec(v.point_count).str(" bytes=").dec(m.size).str(" fnv=").hex(fnv(2166136261u, m.data, m.size));
    } else {
      l.str("chunk undecodable bytes=").dec(m.size);
    }
    emit(l.c_str());
    server_iso_.release(m.peer);
  }
}

Status GoldenScenario::run(EmitFn emit, ScenarioTiming* timing) {
  AgentConfig cfg;
  cfg.node_id = kAgentNode;
  cfg.session = kSession;
  cfg.watchdog_us = 1'200'000;  // the server acks the 2 Hz heartbeat
  cfg.T_base_sensor.t = Vec3f{0.0f, 0.0f, 0.5f};
  cfg.keyframe.min_distance_m = 0.5f;
  cfg.link.bandwidth_bytes_per_s = 30'000;
  cfg.scan.point_budget = 600;
  const Status st = agent_.init(cfg, 0);
  if (st != Status::kOk) return st;
  ScenarioTiming t_local;
  ScenarioTiming& tm = timing != nullptr ? *timing : t_local;

  for (TimeUs t = 0; t <= kRunUs; t += 1000) {
    // The robot moves with the last command (unicycle, 1 ms).
    float s, c;
    fmath::sincos(yaw_, s, c);
    x_ += drive_.v * 0.001f * c;
    y_ += drive_.v * 0.001f * s;
    yaw_ = fmath::wrap_pi(yaw_ + drive_.w * 0.001f);
    if (t % 10000 == 0) {
      Pose3f T_A_B;
      T_A_B.t = Vec3f{x_, y_, 0.0f};
      float hs, hc;
      fmath::sincos(0.5f * yaw_, hs, hc);
      T_A_B.q = Quatf{hc, 0.0f, 0.0f, hs};
      agent_.on_odometry(T_A_B, t);
    }
    if (t % 100000 == 5000 && t / 100000 < kScans) {
      const uint32_t scan = static_cast<uint32_t>(t / 100000);
      for (uint32_t first = 0; first < kPointsPerScan; first += config::kMaxChunkPoints) {
        const uint32_t n = kPointsPerScan - first < config::kMaxChunkPoints ? kPointsPerScan - first : config::kMaxChunkPoints;
        make_chunk(scan, first, n);
        const uint32_t t0 = ticks_ != nullptr ? ticks_->now_ticks() : 0;
        agent_.on_scan_chunk(chunk_, n, t + first / config::kMaxChunkPoints);
        const uint32_t t1 = ticks_ != nullptr ? ticks_->now_ticks() : 0;
        tm.ingest_ticks += t1 - t0;
        tm.points += n;
      }
      const uint32_t t0 = ticks_ != nullptr ? ticks_->now_ticks() : 0;
      agent_.on_end_of_scan(t + 100);
      const uint32_t t1 = ticks_ != nullptr ? ticks_->now_ticks() : 0;
      tm.end_of_scan_ticks += t1 - t0;
      ++tm.scans;
      const VoxelDownsampler& ds = agent_.downsampler();
      uint32_t h = 2166136261u;
      for (size_t i = 0; i < ds.voxel_count(); ++i) {
        const Vec3f p = ds.centroid(i);
        h = fnv(h, &p, sizeof p);
      }
      const ScanCounters& sc = agent_.counters().scan;
      LineWriter l;
      l.str("scan ").dec(scan).str(" voxels=").dec(ds.voxel_count()).str(" level=").dec(ds.level());
      l.str(" accepted=").dec(sc.accepted).str(" centroids=").hex(h);
      emit(l.c_str());
      if (scan == 0) {
        l.clear();
        const Vec3f p = ds.centroid(0);
        l.str("scan 0 first x=").bits(p.x).str(" y=").bits(p.y).str(" z=").bits(p.z);
        emit(l.c_str());
      }
    }
    if (t == 10000) {
      protocol::ControlCommand cmd;
      cmd.command = protocol::Command::kStart;
      cmd.session = kSession;
      cmd.seq = 1;
      server_end_.send(protocol::encode(cmd, protocol::kServerNode, kAgentNode), 0);
    }
    if (t == 20000) {
      // Four corners, densified to 0.25 m as a planner's path would be (the follower's per-step cost
      // grows with the vertices within braking distance).
      static const float kWay[][2] = {{0.0f, 0.0f}, {2.5f, 0.0f}, {2.5f, 1.5f}, {0.5f, 2.0f}};
      protocol::Path p;
      p.agent = kAgentNode;
      p.session = kSession;
      p.sequence = 1;
      uint16_t n = 0;
      for (uint16_t i = 0; i + 1 < 4; ++i)
        for (uint16_t k = 0; k < 8; ++k) {
          const float u = static_cast<float>(k) / 8.0f;
          p.waypoints[n++] = protocol::Waypoint{kWay[i][0] + u * (kWay[i + 1][0] - kWay[i][0]),
                                                kWay[i][1] + u * (kWay[i + 1][1] - kWay[i][1]), 0.0f, 0};
        }
      p.waypoints[n++] = protocol::Waypoint{kWay[3][0], kWay[3][1], 0.0f, 0};
      p.waypoint_count = n;
      uint8_t buf[protocol::path_bytes(25)];
      const Result<size_t> bytes = protocol::encode_path(p, buf, sizeof buf);
      if (bytes.ok()) server_iso_.send(kAgentNode, buf, *bytes, t);
    }
    agent_.step(t);
    server_step(t, emit);
    if (t % 100000 == 0) {
      LineWriter l;
      l.str("cmd t=").dec(t / 1000).str("ms v=").bits(drive_.v).str(" w=").bits(drive_.w);
      l.str(" x=").bits(x_).str(" y=").bits(y_);
      emit(l.c_str());
    }
  }
  const AgentCounters& k = agent_.counters();
  LineWriter l;
  l.str("commands n=").dec(drive_.count).str(" fnv=").hex(drive_.digest);
  emit(l.c_str());
  l.clear();
  l.str("frames agent->server n=").dec(agent_end_.digest_count).str(" fnv=").hex(agent_end_.digest);
  emit(l.c_str());
  l.clear();
  l.str("counters points=").dec(k.scan.points_in).str(" accepted=").dec(k.scan.accepted);
  l.str(" nonfinite=").dec(k.scan.dropped_non_finite).str(" self=").dec(k.scan.dropped_self_hit);
  l.str(" far=").dec(k.scan.dropped_too_far).str(" near=").dec(k.scan.dropped_too_near);
  l.str(" height=").dec(k.scan.dropped_height).str(" coarsenings=").dec(k.scan.coarsenings);
  emit(l.c_str());
  l.clear();
  l.str("counters keyframes made=").dec(k.keyframe.made).str(" sent=").dec(k.keyframe.sent);
  l.str(" dropped=").dec(k.keyframe.dropped_queue_full + k.keyframe.dropped_stale);
  l.str(" bytes=").dec(k.keyframe.bytes_sent).str(" paths=").dec(k.follower.paths_accepted);
  l.str(" watchdog=").dec(k.follower.watchdog_stops).str(" heartbeats=").dec(k.link.heartbeats_sent);
  emit(l.c_str());
  return Status::kOk;
}

}  // namespace muitare::firmware::golden
