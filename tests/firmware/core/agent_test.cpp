// The whole Agent against a fake server over an in-memory CAN link: keyframes reach the server intact
// and within the bandwidth budget, stale keyframes are dropped, paths are followed on a kinematic robot,
// watchdog / e-stop stop it, malformed / stale / foreign paths and frame floods are counted and never
// acted upon, heartbeats at their rate, and nothing allocates after init().
#include "firmware/core/agent.hpp"
#include "firmware/core/drive/can_drive.hpp"
#include "firmware/core/drive/drive_odometry.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "tests/firmware/support/fake_bus.hpp"
#include "tests/firmware/support/malloc_counter.hpp"

namespace muitare::firmware {
namespace {

using testing::FakeServer;
using testing::Link;
using testing::RecordingDrive;

constexpr uint8_t kNode = 3;
constexpr uint16_t kSession = 77;

// A robot on a unicycle model, its lidar seeing the walls of a 16 x 16 m room.
struct Robot {
  Pose2f pose{};
  void integrate(float v, float w, float dt) {
    pose.x += v * dt * std::cos(pose.yaw);
    pose.y += v * dt * std::sin(pose.yaw);
    pose.yaw += w * dt;
  }
  Pose3f T_A_B() const {
    Pose3f p;
    p.t = Vec3f{pose.x, pose.y, 0};
    p.q = Quatf{std::cos(pose.yaw / 2), 0, 0, std::sin(pose.yaw / 2)};
    return p;
  }
};

std::vector<LidarPoint> room_scan(uint32_t seed, size_t n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> a(0, 2 * static_cast<float>(M_PI)), z(-1.5f, 2.5f);
  std::vector<LidarPoint> pts(n);
  for (auto& p : pts) {
    const float th = a(rng), c = std::cos(th), s = std::sin(th);
    const float r = 8.0f / std::fmax(std::fabs(c), std::fabs(s));  // square room, half-width 8 m
    p.x = r * c;
    p.y = r * s;
    p.z = z(rng);
  }
  return pts;
}

AgentConfig base_config() {
  AgentConfig c;
  c.node_id = kNode;
  c.session = kSession;
  c.auto_start = true;
  c.watchdog_us = 0;
  c.T_base_sensor.t = Vec3f{0.1f, 0, 0.5f};
  return c;
}

// Everything for one run; big, so it lives on the heap (before any counting starts).
struct Rig {
  explicit Rig(const AgentConfig& cfg) : server(link.server_port, cfg.link.can_fd), agent(link.agent_port, drive) {
    EXPECT_EQ(agent.init(cfg, 0), Status::kOk);
    scan = room_scan(1, 4000);
  }
  // Runs until `until_us` at 1 ms: odometry at 100 Hz, a scan (10 chunks) every 100 ms, the robot moves
  // with the last drive command, the server answers ISO-TP.
  void run(TimeUs until_us, bool server_alive = true, bool move = true) {
    for (; now <= until_us; now += 1000) {
      if (move) robot.integrate(drive.last_v, drive.last_w, 0.001f);
      if (now % 10000 == 0 && feed_odometry) agent.on_odometry(robot.T_A_B(), now);
      if (now % 100000 == 0) {
        for (size_t i = 0; i < scan.size(); i += 400) agent.on_scan_chunk(scan.data() + i, 400, now);
        agent.on_end_of_scan(now);
      }
      agent.step(now);
      if (server_alive) server.pump(now);
      else while (!link.to_server.empty()) { can::Frame f; link.to_server.pop(f); }
    }
  }
  Link link;
  RecordingDrive drive;
  FakeServer server;
  Agent agent;
  Robot robot;
  std::vector<LidarPoint> scan;
  TimeUs now = 0;
  bool feed_odometry = true;
};

protocol::Path make_path(uint32_t seq, std::vector<std::pair<float, float>> w, uint16_t session = kSession) {
  protocol::Path p;
  p.agent = kNode;
  p.session = session;
  p.sequence = seq;
  p.waypoint_count = static_cast<uint16_t>(w.size());
  for (size_t i = 0; i < w.size(); ++i) p.waypoints[i] = protocol::Waypoint{w[i].first, w[i].second, 0, 0};
  return p;
}

TEST(Agent, RefusesBadConfigurations) {
  Link link;
  RecordingDrive drive;
  auto agent = std::make_unique<Agent>(link.agent_port, drive);
  AgentConfig c = base_config();
  c.node_id = 0;
  EXPECT_EQ(agent->init(c, 0), Status::kInvalidArgument);
  c.node_id = protocol::kMaxAgents + 1;
  EXPECT_EQ(agent->init(c, 0), Status::kInvalidArgument);
  c = base_config();
  c.session = 0;
  EXPECT_EQ(agent->init(c, 0), Status::kInvalidArgument);
  c = base_config();
  c.T_base_sensor.q = Quatf{2, 0, 0, 0};
  EXPECT_EQ(agent->init(c, 0), Status::kInvalidArgument);
  c = base_config();
  c.link.burst_bytes = 100;  // smaller than one chunk: would never send
  EXPECT_EQ(agent->init(c, 0), Status::kInvalidArgument);
  EXPECT_EQ(agent->state(), AgentState::kUninitialized);
  agent->step(1000);  // harmless
  EXPECT_EQ(drive.count, 0u);
}

// Standing still without a plan (its first keyframe may have been lost), the agent sends a keyframe
// every unplanned_keyframe_us; once a path was accepted, only motion makes keyframes again. A repeat
// of the path it follows (a duplicate) is acknowledged and not counted as a new one.
TEST(Agent, UnplannedAgentSendsKeyframesStandingStillUntilItsFirstPath) {
  AgentConfig c = base_config();
  c.link.bandwidth_bytes_per_s = 200000;
  c.keyframe.unplanned_keyframe_us = 2'000'000;
  auto rig = std::make_unique<Rig>(c);
  rig->run(5'000'000, true, /*move=*/false);  // scans every 100 ms from 0 to 5 s, no motion
  const KeyframeCounters& k = rig->agent.counters().keyframe;
  EXPECT_EQ(k.made, 3u) << "at 0 s (the first scan), 2 s and 4 s";
  EXPECT_EQ(k.made_without_motion, 2u);
  ASSERT_EQ(rig->server.send_path(make_path(1, {{0, 0}, {0.1f, 0}}), rig->now), Status::kOk);
  rig->run(5'300'000, true, false);
  ASSERT_EQ(rig->agent.counters().follower.paths_accepted, 1u);
  ASSERT_EQ(rig->server.send_path(make_path(1, {{0, 0}, {0.1f, 0}}), rig->now), Status::kOk);  // the same again
  rig->run(9'000'000, true, false);
  EXPECT_EQ(rig->agent.counters().follower.paths_duplicate, 1u);
  EXPECT_EQ(rig->agent.counters().follower.paths_accepted, 1u);
  EXPECT_EQ(rig->agent.counters().follower.paths_rejected_stale, 0u);
  EXPECT_EQ(k.made, 3u) << "planned now: no more keyframes without motion";
  int ok_acks = 0;
  for (const auto& ack : rig->server.acks)
    if (ack.acked_type == protocol::MsgType::kIsoTpPhysical && ack.detail == 1 && ack.code == Status::kOk) ++ok_acks;
  EXPECT_EQ(ok_acks, 2) << "both copies acknowledged";
}

// unplanned_keyframe_us = 0: the old behaviour, one keyframe at boot and then only on motion.
TEST(Agent, UnplannedKeyframesCanBeSwitchedOff) {
  AgentConfig c = base_config();
  c.link.bandwidth_bytes_per_s = 200000;
  c.keyframe.unplanned_keyframe_us = 0;
  auto rig = std::make_unique<Rig>(c);
  rig->run(5'000'000, true, false);
  EXPECT_EQ(rig->agent.counters().keyframe.made, 1u);
}

// One keyframe, sent as `stream` says (CAN FD): every chunk reaches the server with the keyframe's
// pose, in order, and the points are the downsampler's centroids in order. Stream frames: chunk 0 is
// the head (no points), chunks 1.. carry 9 points each; ISO-TP: chunks of points_per_chunk points.
void expect_one_keyframe_intact(bool stream) {
  AgentConfig c = base_config();
  c.link.bandwidth_bytes_per_s = 200000;  // plenty
  c.link.keyframe_stream = stream;
  auto rig = std::make_unique<Rig>(c);
  rig->run(150000);  // scans at 0 and 100 ms; only the first is a keyframe (no motion)
  const AgentCounters& k = rig->agent.counters();
  EXPECT_EQ(k.keyframe.made, 1u);
  EXPECT_EQ(k.keyframe.skipped_no_motion, 1u);
  EXPECT_EQ(k.keyframe.sent, 1u);
  const size_t voxels = rig->agent.downsampler().voxel_count();
  ASSERT_GT(voxels, 100u);
  const size_t chunks = stream ? protocol::keyframe_stream_chunks_for(voxels)
                               : (voxels + c.link.points_per_chunk - 1) / c.link.points_per_chunk;  // kPointsPerChunk by default
  ASSERT_EQ(rig->server.chunks.size(), chunks);
  EXPECT_EQ(rig->server.stream_frames, stream ? chunks : 0u);
  EXPECT_EQ(rig->server.stream_orphan_frames, 0u);
  size_t total = 0;
  for (size_t i = 0; i < chunks; ++i) {
    const auto& ch = rig->server.chunks[i];
    EXPECT_EQ(ch.header.agent, kNode);
    EXPECT_EQ(ch.header.session, kSession);
    EXPECT_EQ(ch.header.keyframe_id, 0u);
    EXPECT_EQ(ch.header.chunk_index, i);
    EXPECT_EQ(ch.header.chunk_count, chunks);
    if (stream) {
      const size_t points = i == 0 ? 0 : std::min(protocol::kStreamPointsPerFrame, voxels - protocol::kStreamPointsPerFrame * (i - 1));
      EXPECT_EQ(ch.points.size(), points);
    }
    // T_A_S = T_A_B (identity at start) * T_B_S.
    EXPECT_NEAR(ch.header.T_A_S.t.x, 0.1f, 1e-6f);
    EXPECT_NEAR(ch.header.T_A_S.t.z, 0.5f, 1e-6f);
    for (size_t j = 0; j < ch.points.size(); ++j, ++total) {
      // The second scan's grid is the same cloud, so the agent's current grid is the reference.
      const Vec3f want = rig->agent.downsampler().centroid(total);
      EXPECT_NEAR(ch.points[j].x, want.x, 0.005f + 1e-5f);
      EXPECT_NEAR(ch.points[j].y, want.y, 0.005f + 1e-5f);
      EXPECT_NEAR(ch.points[j].z, want.z, 0.005f + 1e-5f);
    }
  }
  EXPECT_EQ(total, voxels);
  EXPECT_EQ(k.keyframe.bytes_sent, [&] {
    size_t b = 0;
    for (auto& ch : rig->server.chunks) b += ch.bytes;
    return b;
  }());
}

// ISO-TP chunks: the default (docs/protocol.md, "Keyframe stream": session 10 measured the stream as the
// default and kept it opt-in).
TEST(Agent, KeyframesReachTheServerIntactWithTheirPose) {
  ASSERT_FALSE(AgentConfig{}.link.keyframe_stream);
  expect_one_keyframe_intact(false);
}

TEST(Agent, KeyframesReachTheServerIntactWithTheirPoseAsStreamFrames) { expect_one_keyframe_intact(true); }

TEST(Agent, KeyframeTrafficStaysWithinTheBandwidthBudgetAndDropsStaleOnes) {
  AgentConfig c = base_config();
  c.link.bandwidth_bytes_per_s = 5000;
  c.link.burst_bytes = 2000;
  c.keyframe.min_distance_m = 0.0f;  // every scan a keyframe: 10 per second, far more than 5 kB/s carries
  c.keyframe.min_rotation_rad = 0.0f;
  auto rig = std::make_unique<Rig>(c);
  rig->run(10'000'000);
  const KeyframeCounters& k = rig->agent.counters().keyframe;
  EXPECT_LE(k.bytes_sent, 5000u * 10u + 2000u + 1100u);  // rate x time + burst (+ one chunk in flight)
  EXPECT_GE(k.bytes_sent, 5000u * 10u * 9u / 10u);       // and the budget is actually used
  EXPECT_GT(k.dropped_queue_full + k.dropped_stale, 50u);
  EXPECT_LE(rig->agent.keyframes_queued(), config::kKeyframeQueue);
  EXPECT_EQ(k.made, k.sent + k.dropped_queue_full + k.dropped_stale + rig->agent.keyframes_queued() -
                        /* partially sent ones are counted in dropped_* too */ 0u);
}

TEST(Agent, FollowsAPathFromTheServerToItsEnd) {
  AgentConfig c = base_config();
  auto rig = std::make_unique<Rig>(c);
  rig->run(50000);
  ASSERT_EQ(rig->server.send_path(make_path(1, {{0, 0}, {4, 0}, {4, 3}}), rig->now), Status::kOk);
  rig->run(30'000'000);
  const FollowerCounters& f = rig->agent.counters().follower;
  EXPECT_EQ(f.paths_accepted, 1u);
  EXPECT_EQ(f.paths_completed, 1u);
  EXPECT_NEAR(rig->robot.pose.x, 4.0f, 0.25f);
  EXPECT_NEAR(rig->robot.pose.y, 3.0f, 0.25f);
  EXPECT_EQ(rig->drive.last_v, 0.0f);
  ASSERT_FALSE(rig->server.acks.empty());
  EXPECT_EQ(rig->server.acks.back().code, Status::kOk);
  EXPECT_EQ(rig->server.acks.back().seq, 1u);
}

TEST(Agent, RejectsStaleForeignAndMalformedPathsAndKeepsTheCurrentOne) {
  AgentConfig c = base_config();
  auto rig = std::make_unique<Rig>(c);
  rig->run(50000);
  ASSERT_EQ(rig->server.send_path(make_path(10, {{0, 0}, {20, 0}}), rig->now), Status::kOk);
  rig->run(1'000'000);
  EXPECT_GT(rig->drive.last_v, 0.3f);
  ASSERT_EQ(rig->server.send_path(make_path(9, {{0, 0}, {0, -20}}), rig->now), Status::kOk);  // stale
  rig->run(1'200'000);
  ASSERT_EQ(rig->server.send_path(make_path(11, {{0, 0}, {0, -20}}, kSession + 1), rig->now), Status::kOk);
  rig->run(1'400'000);
  // Corrupt a valid path's CRC.
  uint8_t buf[protocol::kMaxPathBytes];
  const auto n = protocol::encode_path(make_path(12, {{0, 0}, {0, -20}}), buf, sizeof buf);
  ASSERT_TRUE(n.ok());
  buf[14] ^= 0x40;
  ASSERT_EQ(rig->server.send_raw(kNode, buf, *n, rig->now), Status::kOk);
  rig->run(1'600'000);
  // Decodes, but a coordinate beyond the follower's bound.
  ASSERT_EQ(rig->server.send_path(make_path(13, {{0, 0}, {1e6f, 0}}), rig->now), Status::kOk);
  rig->run(1'800'000);
  const FollowerCounters& f = rig->agent.counters().follower;
  EXPECT_EQ(f.paths_accepted, 1u);
  EXPECT_EQ(f.paths_rejected_stale, 1u);
  EXPECT_EQ(f.paths_rejected_session, 1u);
  EXPECT_EQ(f.paths_rejected_malformed, 2u);
  EXPECT_EQ(rig->agent.follower().seq(), 10u);
  EXPECT_NEAR(rig->robot.pose.y, 0.0f, 0.05f);  // still driving along +x
  EXPECT_GT(rig->drive.last_v, 0.3f);
}

TEST(Agent, WatchdogStopsTheRobotWhenTheServerFallsSilent) {
  AgentConfig c = base_config();
  c.watchdog_us = 500'000;
  auto rig = std::make_unique<Rig>(c);
  rig->run(50000);
  ASSERT_EQ(rig->server.send_path(make_path(1, {{0, 0}, {50, 0}}), rig->now), Status::kOk);
  rig->run(400'000);
  EXPECT_EQ(rig->agent.state(), AgentState::kExploring);
  // The server acknowledges heartbeats (2 Hz): that alone keeps the watchdog fed.
  rig->run(2'000'000);
  EXPECT_GT(rig->drive.last_v, 0.3f);
  // Silence: the server stops answering and sending.
  rig->run(2'600'000, /*server_alive=*/false);
  EXPECT_EQ(rig->agent.state(), AgentState::kWatchdogStop);
  EXPECT_EQ(rig->drive.last_v, 0.0f);
  EXPECT_EQ(rig->drive.last_w, 0.0f);
  EXPECT_EQ(rig->agent.counters().follower.watchdog_stops, 1u);
  // Heard again: no longer tripped, but the old path is gone; it needs a new one.
  rig->server.send_control(protocol::Command::kStart, kNode, kSession, 1);
  rig->run(2'700'000);
  EXPECT_EQ(rig->agent.state(), AgentState::kExploring);
  EXPECT_EQ(rig->drive.last_v, 0.0f);
}

TEST(Agent, EmergencyStopLatchesUntilClearedAndBlocksPaths) {
  AgentConfig c = base_config();
  auto rig = std::make_unique<Rig>(c);
  rig->run(50000);
  ASSERT_EQ(rig->server.send_path(make_path(1, {{0, 0}, {50, 0}}), rig->now), Status::kOk);
  rig->run(1'000'000);
  ASSERT_GT(rig->drive.last_v, 0.3f);
  rig->server.send_control(protocol::Command::kEmergencyStop, protocol::kBroadcast, 0, 1);
  rig->run(1'010'000);
  EXPECT_EQ(rig->agent.state(), AgentState::kEmergencyStop);
  EXPECT_EQ(rig->drive.last_v, 0.0f);
  ASSERT_EQ(rig->server.send_path(make_path(2, {{0, 0}, {50, 0}}), rig->now), Status::kOk);
  rig->server.send_control(protocol::Command::kStart, kNode, kSession, 2);  // refused while latched
  rig->run(1'500'000);
  EXPECT_EQ(rig->agent.state(), AgentState::kEmergencyStop);
  EXPECT_EQ(rig->drive.last_v, 0.0f);
  EXPECT_EQ(rig->agent.counters().follower.paths_rejected_not_running, 1u);
  rig->server.send_control(protocol::Command::kClearEmergencyStop, kNode, kSession, 3);
  rig->run(1'600'000);
  EXPECT_EQ(rig->agent.state(), AgentState::kStopped);
  rig->server.send_control(protocol::Command::kStart, kNode, kSession, 4);
  ASSERT_EQ(rig->server.send_path(make_path(3, {{rig->robot.pose.x, 0}, {50, 0}}), rig->now), Status::kOk);
  rig->run(2'500'000);
  EXPECT_EQ(rig->agent.state(), AgentState::kExploring);
  EXPECT_GT(rig->drive.last_v, 0.3f);
  EXPECT_EQ(rig->agent.counters().follower.emergency_stops, 1u);
  // The local input works too, and stops at once.
  rig->agent.emergency_stop();
  EXPECT_EQ(rig->drive.last_v, 0.0f);
}

TEST(Agent, WaitsForStartUnlessAutoStart) {
  AgentConfig c = base_config();
  c.auto_start = false;
  auto rig = std::make_unique<Rig>(c);
  rig->run(50000);
  EXPECT_EQ(rig->agent.state(), AgentState::kIdle);
  ASSERT_EQ(rig->server.send_path(make_path(1, {{0, 0}, {50, 0}}), rig->now), Status::kOk);
  rig->run(500000);
  EXPECT_EQ(rig->drive.last_v, 0.0f);
  EXPECT_EQ(rig->agent.counters().follower.paths_rejected_not_running, 1u);
  rig->server.send_control(protocol::Command::kStart, kNode, kSession + 5, 1);  // another session
  rig->run(600000);
  EXPECT_EQ(rig->agent.state(), AgentState::kIdle);
  EXPECT_EQ(rig->agent.counters().follower.commands_rejected, 1u);
  rig->server.send_control(protocol::Command::kStart, kNode, 0, 2);
  rig->run(700000);
  EXPECT_EQ(rig->agent.state(), AgentState::kExploring);
}

TEST(Agent, HeartbeatsAtTheirRateWithStateAndSession) {
  AgentConfig c = base_config();
  c.link.heartbeat_period_us = 250'000;
  auto rig = std::make_unique<Rig>(c);
  rig->run(10'000'000);
  const auto& hb = rig->server.heartbeats;
  EXPECT_GE(hb.size(), 40u);
  EXPECT_LE(hb.size(), 41u);
  EXPECT_EQ(hb.back().session, kSession);
  EXPECT_EQ(hb.back().state, protocol::AgentState::kExploring);
  for (size_t i = 1; i < hb.size(); ++i) EXPECT_EQ(hb[i].counter, (hb[i - 1].counter + 1) & 0x0F);
  EXPECT_NEAR(static_cast<double>(hb.back().uptime_ms), 10000.0, 300.0);
}

TEST(Agent, BadLidarAndOdometryInputIsCountedNotUsed) {
  AgentConfig c = base_config();
  auto rig = std::make_unique<Rig>(c);
  Agent& a = rig->agent;
  a.on_scan_chunk(rig->scan.data(), 100, 5000);
  a.on_scan_chunk(rig->scan.data(), 100, 4000);  // earlier than the previous chunk
  a.on_scan_chunk(nullptr, 100, 6000);           // no buffer: nothing read
  EXPECT_EQ(a.counters().scan.chunks_out_of_order, 1u);
  EXPECT_EQ(a.counters().scan.dropped_out_of_order, 100u);
  Pose3f bad;
  bad.t.x = std::numeric_limits<float>::quiet_NaN();
  a.on_odometry(bad, 1000);
  bad = Pose3f{};
  bad.q = Quatf{0.5f, 0, 0, 0};  // not unit
  a.on_odometry(bad, 1000);
  bad = Pose3f{};
  bad.t.x = 1e9f;
  a.on_odometry(bad, 1000);
  a.on_odometry(Pose3f{}, 2000);
  a.on_odometry(Pose3f{}, 1500);  // time going backwards
  EXPECT_EQ(a.counters().follower.odometry_rejected, 4u);
  a.on_end_of_scan(7000);
  EXPECT_EQ(a.counters().keyframe.made, 1u);  // with the one valid pose
}

TEST(Agent, FloodOfHostileFramesKeepsItSafeAndCounted) {
  AgentConfig c = base_config();
  auto rig = std::make_unique<Rig>(c);
  rig->run(50000);
  std::mt19937 rng(3);
  for (int round = 0; round < 50; ++round) {
    for (int i = 0; i < 400; ++i) {
      can::Frame f{};
      // Half addressed to us from the server (ISO-TP, control, anything), half random identifiers.
      const uint32_t id = (i % 2 == 0) ? protocol::make_id(static_cast<protocol::Priority>(rng() % 8),
                                                           static_cast<uint8_t>(rng() % 4),
                                                           static_cast<protocol::MsgType>(rng() % 2 ? 0xDA : rng() % 256),
                                                           kNode, 0)
                                       : static_cast<uint32_t>(rng()) & CAN_EFF_MASK;
      f.can_id = id | ((rng() % 16 == 0) ? 0u : CAN_EFF_FLAG) | ((rng() % 32 == 0) ? CAN_RTR_FLAG : 0u);
      f.len = static_cast<uint8_t>(rng() % 65);
      f.flags = (rng() % 2) ? CANFD_FDF : 0;
      for (auto& b : f.data) b = static_cast<uint8_t>(rng());
      rig->link.to_agent.push(f);
    }
    rig->run(rig->now + 20000);
    ASSERT_TRUE(std::isfinite(rig->drive.last_v));
    ASSERT_LE(rig->drive.last_v, 3.0f);
  }
  const AgentCounters& k = rig->agent.counters();
  EXPECT_GE(k.link.frames_rx, 20000u);
  EXPECT_GT(k.link.frames_rx_ignored + k.link.frames_rx_malformed, 1000u);
  EXPECT_EQ(k.follower.paths_accepted, 0u);
  EXPECT_NE(rig->agent.state(), AgentState::kUninitialized);
}

TEST(Agent, NothingAllocatesAfterInit) {
  if (!malloc_counter::available()) GTEST_SKIP() << "malloc interposition off under sanitizers";
  AgentConfig c = base_config();
  c.watchdog_us = 500'000;
  c.keyframe.min_distance_m = 0.2f;
  auto rig = std::make_unique<Rig>(c);
  rig->server.chunks.reserve(10000);
  rig->server.heartbeats.reserve(1000);
  rig->server.acks.reserve(1000);
  for (auto& ch : rig->server.chunks) ch.points.reserve(config::kPointsPerChunk);
  // The agent-side work only: no server pump (the fake server's vectors allocate) except at the end.
  rig->run(50000);
  ASSERT_EQ(rig->server.send_path(make_path(1, {{0, 0}, {5, 0}, {5, 5}}), rig->now), Status::kOk);
  protocol::Ack ack;
  ack.acked_type = protocol::MsgType::kHeartbeat;
  const can::Frame server_ack = protocol::encode(ack, protocol::kServerNode, kNode);
  malloc_counter::start();
  for (TimeUs t = rig->now; t < rig->now + 3'000'000; t += 1000) {
    Agent& a = rig->agent;
    rig->robot.integrate(rig->drive.last_v, rig->drive.last_w, 0.001f);
    if (t % 10000 == 0) a.on_odometry(rig->robot.T_A_B(), t);
    if (t % 100000 == 0) {
      for (size_t i = 0; i < rig->scan.size(); i += 400) a.on_scan_chunk(rig->scan.data() + i, 400, t);
      a.on_end_of_scan(t);
    }
    if (t % 100000 == 0) rig->link.to_agent.push(server_ack);  // feeds the watchdog
    a.step(t);
    while (!rig->link.to_server.empty()) {  // drain without the server
      can::Frame f;
      rig->link.to_server.pop(f);
    }
  }
  const long allocations = malloc_counter::stop();
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(rig->agent.counters().keyframe.made, 5u);
  EXPECT_GT(rig->agent.counters().follower.control_steps, 100u);
}

}  // namespace
}  // namespace muitare::firmware

namespace muitare::firmware {
namespace {
TEST(MallocCounter, SeesAnAllocation) {
  if (!malloc_counter::available()) GTEST_SKIP() << "malloc interposition off under sanitizers";
  malloc_counter::start();
  int* volatile p = new int(7);
  const long n = malloc_counter::stop();
  delete p;
  EXPECT_EQ(n, 1);
}
}  // namespace
}  // namespace muitare::firmware

namespace muitare::firmware {
namespace {

TEST(Agent, FuzzedPathMessagesAreRejectedAndCounted) {
  AgentConfig c = base_config();
  auto rig = std::make_unique<Rig>(c);
  rig->run(50000);
  std::mt19937 rng(11);
  uint8_t buf[protocol::kMaxPathBytes];
  uint32_t sent = 0;
  for (int i = 0; i < 300; ++i) {
    // Start from a valid encoding half the time and flip bytes; otherwise pure noise with a path header.
    size_t n;
    if (i % 2 == 0) {
      const auto enc = protocol::encode_path(make_path(100 + i, {{0, 0}, {1, 1}, {2, 0}}), buf, sizeof buf);
      ASSERT_TRUE(enc.ok());
      n = *enc;
      const int flips = 1 + static_cast<int>(rng() % 4);
      for (int f = 0; f < flips; ++f) buf[rng() % n] ^= static_cast<uint8_t>(1u << (rng() % 8));
    } else {
      n = 2 + rng() % (sizeof buf - 2);
      for (size_t k = 0; k < n; ++k) buf[k] = static_cast<uint8_t>(rng());
      buf[0] = static_cast<uint8_t>(protocol::PayloadKind::kPath);
      buf[1] = protocol::kPathVersion;
    }
    if (rig->server.send_raw(kNode, buf, n, rig->now) == Status::kOk) ++sent;
    rig->run(rig->now + 30000);
  }
  const FollowerCounters& f = rig->agent.counters().follower;
  EXPECT_GT(sent, 250u);
  // A flipped bit either breaks the CRC (rejected) or, rarely, hits nothing checked; never more accepted
  // paths than valid messages, and every one of them accounted for.
  EXPECT_EQ(f.paths_accepted, 0u);
  EXPECT_GE(f.paths_rejected_malformed + f.paths_rejected_session + f.paths_rejected_stale, sent - 5);
  EXPECT_LE(rig->drive.last_v, 3.0f);
}

TEST(WheelOdometry, IntegratesArcsAndSkipsGaps) {
  DriveOdometry odo;  // wheel odometry only: planar
  protocol::WheelOdometry m;
  m.forward_mps = 1.0f;
  m.yaw_rate_rps = static_cast<float>(M_PI) / 10.0f;  // a half circle in 10 s, radius 3.18 m
  for (uint32_t t = 0; t <= 10000; t += 20) {
    m.stamp_ms = static_cast<uint16_t>(t + 65000);  // wraps through 65535
    odo.add(m);
  }
  const float R = 10.0f / static_cast<float>(M_PI);
  EXPECT_NEAR(odo.planar().x, 0.0f, 0.01f);
  EXPECT_NEAR(odo.planar().y, 2 * R, 0.01f);
  m.stamp_ms = static_cast<uint16_t>(m.stamp_ms + 2000);  // a 2 s outage: not integrated across
  EXPECT_FALSE(odo.add(m));
  EXPECT_NEAR(odo.planar().y, 2 * R, 0.01f);
}

TEST(CanDrive, SendsSequencedVelocityCommandsToTheDriveNode) {
  Link link;
  CanDrive drive(link.agent_port, 5, 100);
  drive.command(1.25f, -0.5f);
  drive.command(0.0f, 0.0f);
  can::Frame f;
  ASSERT_EQ(link.to_server.pop(f), Status::kOk);
  protocol::CanId id;
  ASSERT_EQ(protocol::decode_id(f, id), Status::kOk);
  EXPECT_EQ(id.dst, protocol::drive_node_of(5));
  protocol::VelocityCommand v;
  ASSERT_EQ(protocol::decode(f, v), Status::kOk);
  EXPECT_NEAR(v.forward_mps, 1.25f, 1e-3f);
  EXPECT_NEAR(v.yaw_rate_rps, -0.5f, 1e-3f);
  EXPECT_EQ(v.seq, 0u);
  EXPECT_FALSE(v.hold);
  ASSERT_EQ(link.to_server.pop(f), Status::kOk);
  ASSERT_EQ(protocol::decode(f, v), Status::kOk);
  EXPECT_EQ(v.seq, 1u);
  EXPECT_TRUE(v.hold);
  EXPECT_EQ(drive.sent(), 2u);
}

}  // namespace
}  // namespace muitare::firmware

namespace muitare::firmware {
namespace {

TEST(Agent, StaleOdometryStopsTheRobot) {
  AgentConfig c = base_config();
  c.watchdog_us = 800'000;  // above the 500 ms heartbeat the server acks
  auto rig = std::make_unique<Rig>(c);
  rig->run(50000);
  ASSERT_EQ(rig->server.send_path(make_path(1, {{0, 0}, {50, 0}}), rig->now), Status::kOk);
  rig->run(1'000'000);
  ASSERT_GT(rig->drive.last_v, 0.3f);
  rig->feed_odometry = false;  // the odometry source dies
  rig->run(1'900'000);
  EXPECT_EQ(rig->agent.state(), AgentState::kWatchdogStop);
  EXPECT_EQ(rig->drive.last_v, 0.0f);
  EXPECT_EQ(rig->agent.counters().follower.odometry_timeouts, 1u);
  EXPECT_EQ(rig->agent.counters().follower.watchdog_stops, 0u);  // the server is still there
}

TEST(Agent, KeyframesTravelOverClassicCanToo) {
  AgentConfig c = base_config();
  c.link.can_fd = false;
  c.link.bandwidth_bytes_per_s = 200000;
  auto rig = std::make_unique<Rig>(c);
  rig->run(400000);
  EXPECT_EQ(rig->agent.counters().keyframe.sent, 1u);
  const size_t voxels = rig->agent.downsampler().voxel_count();
  size_t total = 0;
  for (auto& ch : rig->server.chunks) total += ch.points.size();
  EXPECT_EQ(total, voxels);
  EXPECT_EQ(rig->agent.counters().link.isotp_errors, 0u);
}

TEST(Agent, HeartbeatFlagsARejectedPath) {
  AgentConfig c = base_config();
  auto rig = std::make_unique<Rig>(c);
  rig->run(600000);
  ASSERT_FALSE(rig->server.heartbeats.empty());
  EXPECT_EQ(rig->server.heartbeats.back().error_flags & protocol::kErrPathRejected, 0);
  ASSERT_EQ(rig->server.send_path(make_path(1, {{0, 0}, {50, 0}}, kSession + 1), rig->now), Status::kOk);
  rig->run(1'100'000);
  EXPECT_NE(rig->server.heartbeats.back().error_flags & protocol::kErrPathRejected, 0);
  rig->run(1'600'000);  // latched only until the next heartbeat
  EXPECT_EQ(rig->server.heartbeats.back().error_flags & protocol::kErrPathRejected, 0);
}

}  // namespace
}  // namespace muitare::firmware

namespace muitare::firmware {
namespace {

TEST(Agent, PumpsALidarSource) {
  struct Source : LidarSource {
    std::vector<LidarPoint> pts;
    int calls = 0;
    bool next_chunk(ScanChunk& c) override {
      if (calls >= 3) return false;
      c.points = pts.data() + 100 * calls;
      c.count = 100;
      c.stamp_us = 1000 + static_cast<TimeUs>(calls);
      c.end_of_scan = calls == 2;
      ++calls;
      return true;
    }
  } src;
  src.pts = room_scan(4, 300);
  auto rig = std::make_unique<Rig>(base_config());
  rig->agent.on_odometry(Pose3f{}, 500);
  EXPECT_EQ(rig->agent.pump(src), 3u);
  EXPECT_EQ(rig->agent.counters().scan.points_in, 300u);
  EXPECT_EQ(rig->agent.counters().scan.scans, 1u);
  EXPECT_EQ(rig->agent.counters().keyframe.made, 1u);
}

}  // namespace
}  // namespace muitare::firmware

namespace muitare::firmware {
namespace {

TEST(Agent, OversizedMessagesAreRefusedAtTheFirstFrame) {
  auto rig = std::make_unique<Rig>(base_config());
  rig->run(50000);
  static uint8_t big[3000];
  for (size_t i = 0; i < sizeof big; ++i) big[i] = static_cast<uint8_t>(i);
  big[0] = static_cast<uint8_t>(protocol::PayloadKind::kPath);
  ASSERT_EQ(rig->server.send_raw(kNode, big, sizeof big, rig->now), Status::kOk);
  rig->run(500000);
  EXPECT_EQ(rig->agent.counters().follower.paths_accepted, 0u);
  EXPECT_GE(rig->agent.counters().link.isotp_errors, 1u);  // answered FC OVFLW (N_BUFFER_OVFLW)
  // And the link still works afterwards.
  ASSERT_EQ(rig->server.send_path(make_path(1, {{0, 0}, {5, 0}}), rig->now), Status::kOk);
  rig->run(700000);
  EXPECT_EQ(rig->agent.counters().follower.paths_accepted, 1u);
}

}  // namespace
}  // namespace muitare::firmware

namespace muitare::firmware {
namespace {

TEST(Agent, ReportsItsPoseAtTenHertz) {
  auto rig = std::make_unique<Rig>(base_config());
  rig->run(50000);
  ASSERT_EQ(rig->server.send_path(make_path(1, {{0, 0}, {3, 0}, {3, 3}}), rig->now), Status::kOk);
  rig->run(5'000'000);
  const auto& poses = rig->server.poses;
  EXPECT_GE(poses.size(), 49u);
  EXPECT_LE(poses.size(), 51u);
  EXPECT_NEAR(poses.back().x, rig->robot.pose.x, 0.02f);
  EXPECT_NEAR(poses.back().y, rig->robot.pose.y, 0.02f);
  EXPECT_EQ(rig->agent.counters().link.poses_sent, poses.size());
}

}  // namespace
}  // namespace muitare::firmware
