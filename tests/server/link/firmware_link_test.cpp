// The real firmware core and the server link on one in-process bus: keyframes go up, paths come down.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "firmware/core/agent.hpp"
#include "server/link/server_link.hpp"
#include "shared/bus/mem/mem_bus.hpp"

namespace muitare::server {
namespace {

class RecordingDrive final : public firmware::Drive {
 public:
  void command(float v, float w) override {
    last_v = v;
    last_w = w;
    ++calls;
  }
  float last_v = 0, last_w = 0;
  int calls = 0;
};

constexpr TimeUs kTickUs = 10000;  // the simulator's physics step

struct Rig {
  bus::MemBus bus;
  std::unique_ptr<bus::MemPort> server_port = bus.attach();
  std::unique_ptr<bus::MemPort> agent_port = bus.attach();
  RecordingDrive drive;
  firmware::Agent agent{*agent_port, drive};
  ServerLink link{*server_port, LinkConfig{}};
  TimeUs now = 0;
  Pose3f pose;  // the robot's odometry, fed every millisecond (the firmware stops on stale odometry)

  void run_for(TimeUs us) {
    const TimeUs end = now + us;
    for (; now < end; now += kTickUs) {
      agent.on_odometry(pose, now);
      bus.advance_to(now);
      agent.step(now);
      link.poll(now);
    }
  }
};

// A box room seen from its centre: walls 5 m away, 16 rings.
std::vector<LidarPoint> room_scan() {
  std::vector<LidarPoint> pts;
  for (int ring = 0; ring < 16; ++ring) {
    const double el = (-15.0 + 2.0 * ring) * M_PI / 180.0;
    for (int col = 0; col < 360; ++col) {
      const double az = col * M_PI / 180.0;
      const double dx = std::cos(az), dy = std::sin(az);
      const double t = 5.0 / std::max(std::fabs(dx), std::fabs(dy));
      LidarPoint p;
      p.x = static_cast<float>(t * dx);
      p.y = static_cast<float>(t * dy);
      p.z = static_cast<float>(t * std::tan(el));
      p.ring = static_cast<uint8_t>(ring);
      p.azimuth_cdeg = static_cast<uint16_t>(col * 100);
      pts.push_back(p);
    }
  }
  return pts;
}

TEST(FirmwareServerLink, KeyframesArriveAndPathsAreAccepted) {
  Rig rig;
  firmware::AgentConfig cfg;
  cfg.node_id = 3;
  cfg.session = 77;
  cfg.auto_start = true;
  ASSERT_EQ(rig.agent.init(cfg, 0), Status::kOk);
  const auto scan = room_scan();
  for (int k = 0; k < 3; ++k) {
    rig.pose.t.x = 2.0f * static_cast<float>(k);  // 2 m apart: every scan a keyframe
    rig.agent.on_odometry(rig.pose, rig.now);
    rig.agent.on_scan_chunk(scan.data(), scan.size(), rig.now);
    rig.agent.on_end_of_scan(rig.now);
    rig.run_for(300000);
  }
  rig.run_for(1000000);
  const auto kfs = rig.link.take_keyframes();
  ASSERT_GE(kfs.size(), 2u);
  EXPECT_EQ(kfs[0].agent, 3);
  EXPECT_EQ(kfs[0].session, 77u);
  EXPECT_GT(kfs[0].points_S.size(), 100u);
  // Points come back in the sensor frame: every one near a wall 5 m out (quantization 1 cm + voxel 0.2 m).
  for (const auto& p : kfs[0].points_S)
    EXPECT_NEAR(std::max(std::fabs(p.x()), std::fabs(p.y())), 5.0, 0.25);
  EXPECT_EQ(rig.link.registry().find(3)->session, 77);

  protocol::Path path;
  path.session = 77;
  path.waypoint_count = 3;
  for (int i = 0; i < 3; ++i) path.waypoints[i] = {4.0f + 2.0f * static_cast<float>(i), 0.5f, 0.0f, 0};
  rig.link.send_path(3, path);
  rig.run_for(200000);
  EXPECT_EQ(rig.agent.counters().follower.paths_accepted, 1u);
  EXPECT_GT(rig.drive.last_v, 0.0f);  // it drives toward the path
}

TEST(FirmwareServerLink, GarbageFramesAreCountedNotFatal) {
  Rig rig;
  firmware::AgentConfig cfg;
  cfg.node_id = 1;
  ASSERT_EQ(rig.agent.init(cfg, 0), Status::kOk);
  auto intruder = rig.bus.attach();
  uint8_t junk[64];
  for (int i = 0; i < 500; ++i) {
    for (auto& b : junk) b = static_cast<uint8_t>(i * 37 + (&b - junk) * 11);
    // ISO-TP frames, heartbeats and unknown types, to the server, from agents and strangers.
    const uint32_t ids[] = {protocol::isotp_id(0, 1), protocol::isotp_id(0, 200), 0x0C100001u, 0x1FFFFFFFu};
    can::Frame f = can::make_frame(ids[i % 4], junk, static_cast<uint8_t>(i % 2 ? 8 : 64), i % 2 == 0);
    intruder->send(f, rig.now);
    rig.run_for(1000);
  }
  EXPECT_GT(rig.link.counters().frames_in, 400u);
  EXPECT_TRUE(rig.link.take_keyframes().empty());
}

}  // namespace
}  // namespace muitare::server

namespace muitare::server {
namespace {

TEST(FirmwareServerLink, HeartbeatAcksKeepAnIdleAgentsWatchdogFed) {
  Rig rig;
  firmware::AgentConfig cfg;
  cfg.node_id = 2;
  cfg.auto_start = true;
  ASSERT_EQ(rig.agent.init(cfg, 0), Status::kOk);
  rig.run_for(5000000);  // 5 s, no keyframes, no paths: only heartbeats and their acks
  EXPECT_GE(rig.link.counters().acks_sent, 8u);
  EXPECT_EQ(rig.agent.counters().follower.watchdog_stops, 0u);
  EXPECT_NE(rig.agent.state(), firmware::AgentState::kWatchdogStop);
}

}  // namespace
}  // namespace muitare::server

namespace muitare::server {
namespace {

// The real agent and the server link on a bus that loses 15 % of its frames: a 24-waypoint path (6 CAN
// FD frames and a flow control: 0.85^7 = 32 % arrive whole at a try) reaches the agent through the
// server's bounded re-sends (4 tries: 79 %), acknowledged by the agent; without re-sends 1 in 3 would.
TEST(FirmwareServerLink, PathsOnALossyBusAreResentUntilAcknowledged) {
  bus::MemBusConfig bc;
  bc.faults.loss_probability = 0.15;
  bc.faults.seed = 7;
  bus::MemBus lossy(bc);
  auto server_port = lossy.attach();
  auto agent_port = lossy.attach();
  RecordingDrive drive;
  firmware::Agent agent{*agent_port, drive};
  ServerLink link{*server_port, LinkConfig{}};
  firmware::AgentConfig cfg;
  cfg.node_id = 2;
  cfg.auto_start = true;
  ASSERT_EQ(agent.init(cfg, 0), Status::kOk);
  Pose3f pose;
  TimeUs now = 0;
  auto run_for = [&](TimeUs us) {
    for (const TimeUs end = now + us; now < end; now += kTickUs) {
      agent.on_odometry(pose, now);
      lossy.advance_to(now);
      agent.step(now);
      link.poll(now);
    }
  };
  constexpr int kPaths = 20;
  int taken = 0;
  for (int k = 0; k < kPaths; ++k) {
    protocol::Path path;
    path.session = cfg.session;
    path.waypoint_count = 24;
    for (int i = 0; i < 24; ++i) path.waypoints[i] = {1.0f + static_cast<float>(i), 0.1f * static_cast<float>(k), 0.0f, 0};
    const uint32_t accepted_before = agent.counters().follower.paths_accepted;
    link.send_path(2, path);
    run_for(1000000);  // the replan period: the next plan supersedes this one
    if (agent.counters().follower.paths_accepted > accepted_before) ++taken;
  }
  const PathDeliveryCounters d = link.path_delivery();
  EXPECT_GT(lossy.faults().lost, 50u);
  EXPECT_GT(d.resends, 5u) << "the loss must have cost some first tries";
  EXPECT_GE(taken, 14) << "re-sends bring most paths through";
  EXPECT_GE(d.acked + 4, static_cast<uint64_t>(taken)) << "and the agent's acks come back (some lost too)";
  EXPECT_LE(d.resends, 3u * kPaths) << "bounded";
  EXPECT_EQ(agent.counters().follower.paths_rejected_malformed, 0u);
}

// A path delivered twice whole (a bus duplicate of a single-frame "stop here") is acknowledged again
// and not restarted.
TEST(FirmwareServerLink, ADuplicatedPathIsAcknowledgedNotRestarted) {
  bus::MemBusConfig bc;
  bc.faults.duplicate_probability = 1.0;  // every frame twice
  bus::MemBus dup(bc);
  auto server_port = dup.attach();
  auto agent_port = dup.attach();
  RecordingDrive drive;
  firmware::Agent agent{*agent_port, drive};
  ServerLink link{*server_port, LinkConfig{}};
  firmware::AgentConfig cfg;
  cfg.node_id = 1;
  cfg.auto_start = true;
  ASSERT_EQ(agent.init(cfg, 0), Status::kOk);
  Pose3f pose;
  TimeUs now = 0;
  for (int round = 0; round < 2; ++round) {
    protocol::Path path;
    path.session = cfg.session;
    path.waypoint_count = round == 0 ? 0 : 10;  // a single frame, then 3 frames with consecutive frames
    path.flags = round == 0 ? protocol::kPathFinal : 0;
    for (int i = 0; i < path.waypoint_count; ++i) path.waypoints[i] = {1.0f + static_cast<float>(i), 0.0f, 0.0f, 0};
    link.send_path(1, path);
    for (const TimeUs end = now + 500000; now < end; now += kTickUs) {
      agent.on_odometry(pose, now);
      dup.advance_to(now);
      agent.step(now);
      link.poll(now);
    }
  }
  const auto& f = agent.counters().follower;
  EXPECT_EQ(f.paths_accepted, 2u);
  EXPECT_EQ(f.paths_duplicate, 1u) << "the single-frame path came twice";
  EXPECT_EQ(f.paths_rejected_malformed, 0u) << "duplicated consecutive frames are not a broken transfer";
  EXPECT_EQ(link.path_delivery().acked, 2u);
  EXPECT_GE(link.path_delivery().duplicate_acks, 1u);
  EXPECT_EQ(link.path_delivery().resends, 0u);
}

}  // namespace
}  // namespace muitare::server
