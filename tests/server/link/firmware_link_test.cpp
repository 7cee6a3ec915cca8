// The real firmware core and the server link on one in-process bus: keyframes go up, paths come down.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "firmware/core/agent.hpp"
#include "server/link/server_link.hpp"
#include "shared/bus/mem/mem_bus.hpp"
#include "tests/shared/core/box_room_scan.hpp"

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

using muitare::testing::box_room_scan;

TEST(FirmwareServerLink, KeyframesArriveAndPathsAreAccepted) {
  Rig rig;
  firmware::AgentConfig cfg;
  cfg.node_id = 3;
  cfg.session = 77;
  cfg.auto_start = true;
  ASSERT_EQ(rig.agent.init(cfg, 0), Status::kOk);
  const auto scan = box_room_scan();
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

namespace muitare::server {
namespace {

// Keyframe chunks on a lossy bus (session 5): the real agent makes a keyframe of the same room scan
// every 0.7 s (a robot at 1.5 m/s) for 30 s; the server link acknowledges chunks (KeyframeAck) and the
// agent re-sends the missing ones. What share of the keyframes' points reaches the server?
struct ChunkDelivery {
  double points_share = 0;     // points delivered / points of the keyframes made
  double complete_share = 0;   // keyframes delivered whole / keyframes made
  uint64_t frames = 0;         // every frame on the bus (data, flow control, acks)
  uint32_t resent = 0;
  uint32_t given_up = 0;
  uint64_t acks = 0;
  bool in_order = true;        // keyframe ids delivered strictly increasing (the keyframe store needs it)
};

ChunkDelivery deliver_keyframes(double loss, bool acknowledge, uint32_t seed, uint16_t points_per_chunk = 0,
                                TimeUs n_bs_us = 0, int rounds = -1, TimeUs ack_timeout_us = 0, bool stream = false) {
  bus::MemBusConfig bc;
  bc.faults.loss_probability = loss;
  bc.faults.seed = seed;
  bus::MemBus lossy(bc);
  auto server_port = lossy.attach();
  auto agent_port = lossy.attach();
  RecordingDrive drive;
  auto agent = std::make_unique<firmware::Agent>(*agent_port, drive);
  LinkConfig lc;
  lc.acknowledge_chunks = acknowledge;
  ServerLink link{*server_port, lc};
  firmware::AgentConfig cfg;
  cfg.node_id = 2;
  cfg.auto_start = true;
  cfg.link.bandwidth_bytes_per_s = 40'000;  // the simulation runs' budget
  if (points_per_chunk != 0) cfg.link.points_per_chunk = points_per_chunk;
  if (n_bs_us != 0) cfg.link.isotp_n_bs_us = static_cast<uint32_t>(n_bs_us);
  if (rounds >= 0) cfg.link.chunk_resend_rounds = static_cast<uint8_t>(rounds);
  if (ack_timeout_us != 0) cfg.link.chunk_ack_timeout_us = ack_timeout_us;
  cfg.link.keyframe_stream = stream;
  EXPECT_EQ(agent->init(cfg, 0), Status::kOk);
  const auto scan = box_room_scan();
  Pose3f pose;
  TimeUs now = 0;
  size_t points_made = 0, keyframes_made = 0;
  for (int k = 0; k < 43; ++k) {
    pose.t.x = 1.05f * static_cast<float>(k);
    agent->on_odometry(pose, now);
    agent->on_scan_chunk(scan.data(), scan.size(), now);
    agent->on_end_of_scan(now);
    if (agent->counters().keyframe.made > keyframes_made) {
      keyframes_made = agent->counters().keyframe.made;
      points_made += agent->downsampler().voxel_count();
    }
    for (const TimeUs end = now + 700'000; now < end; now += kTickUs) {
      agent->on_odometry(pose, now);
      lossy.advance_to(now);
      agent->step(now);
      link.poll(now);
    }
  }
  for (const TimeUs end = now + 3'000'000; now < end; now += kTickUs) {  // let the last ones finish
    agent->on_odometry(pose, now);
    lossy.advance_to(now);
    agent->step(now);
    link.poll(now);
  }
  size_t points = 0;
  ChunkDelivery d;
  bool first = true;
  uint32_t last_id = 0;
  for (const auto& kf : link.take_keyframes()) {
    points += kf.points_S.size();
    if (!first && kf.id <= last_id) d.in_order = false;
    first = false;
    last_id = kf.id;
  }
  d.points_share = static_cast<double>(points) / static_cast<double>(points_made);
  d.complete_share = static_cast<double>(link.assembler_counters().keyframes_complete) / static_cast<double>(keyframes_made);
  d.frames = lossy.stats().frames;
  d.resent = agent->counters().keyframe.chunks_resent;
  d.given_up = agent->counters().keyframe.keyframes_given_up;
  d.acks = link.counters().keyframe_acks_sent;
  return d;
}

// Measured (3 seeds, 160-point chunks, N_Bs 100 ms, 6 rounds): without loss nothing is re-sent and the
// bus carries 5 % more frames (one 8-byte KeyframeAck per chunk); at 5 % loss 97 % of the points
// arrive instead of 41 %, at 10 % loss 49 % instead of 18 % (the flow-control round trip per chunk at
// the simulator's 10 ms step, and N_Bs per lost first frame or flow control, bound how many re-sends
// fit before the next keyframes supersede a keyframe).
TEST(FirmwareServerLink, LostKeyframeChunksAreResentUntilAcknowledged) {
  const ChunkDelivery clean_off = deliver_keyframes(0.0, false, 3);
  const ChunkDelivery clean_on = deliver_keyframes(0.0, true, 3);
  EXPECT_DOUBLE_EQ(clean_on.points_share, 1.0);
  EXPECT_DOUBLE_EQ(clean_on.complete_share, 1.0);
  EXPECT_EQ(clean_on.resent, 0u) << "nothing lost, nothing re-sent";
  EXPECT_LE(clean_on.frames, clean_off.frames * 106 / 100) << "acks cost at most 6 % more frames";
  EXPECT_EQ(clean_on.given_up, 0u);

  const ChunkDelivery five_off = deliver_keyframes(0.05, false, 3);
  const ChunkDelivery five_on = deliver_keyframes(0.05, true, 3);
  EXPECT_GE(five_on.points_share, 0.85) << "without re-sends " << five_off.points_share;
  EXPECT_GT(five_on.resent, 50u);
  const ChunkDelivery ten_off = deliver_keyframes(0.10, false, 3);
  const ChunkDelivery ten_on = deliver_keyframes(0.10, true, 3);
  EXPECT_GE(ten_on.points_share, 0.40);
  EXPECT_GE(ten_on.points_share, 2.0 * ten_off.points_share);
  EXPECT_TRUE(five_on.in_order && ten_on.in_order) << "keyframes reach the store in id order";
  // Bounded: at most 6 re-sends per chunk, within the 40 kB/s budget (the token bucket).
  EXPECT_LE(ten_on.resent, 6u * 7u * 43u);
}

// The keyframe stream (session 9): every frame stands alone and is re-sent on its own, so at 10 %
// frame loss (and even 20 %) nearly every keyframe arrives whole, where ISO-TP chunks of 160 points
// deliver about half the points; and without loss it costs no more frames than the chunks.
TEST(FirmwareServerLink, KeyframeStreamDeliversWholeKeyframesUnderLoss) {
  const ChunkDelivery chunks_clean = deliver_keyframes(0.0, true, 3);
  const ChunkDelivery clean = deliver_keyframes(0.0, true, 3, 0, 0, -1, 0, true);
  EXPECT_DOUBLE_EQ(clean.points_share, 1.0);
  EXPECT_DOUBLE_EQ(clean.complete_share, 1.0);
  EXPECT_EQ(clean.resent, 0u);
  EXPECT_LE(clean.frames, chunks_clean.frames * 103 / 100) << "head, acks and 9-point frames cost at most 3 % more";
  const ChunkDelivery chunks_ten = deliver_keyframes(0.10, true, 3);
  const ChunkDelivery ten = deliver_keyframes(0.10, true, 3, 0, 0, -1, 0, true);
  EXPECT_GE(ten.points_share, 0.98) << "ISO-TP chunks: " << chunks_ten.points_share;
  EXPECT_GE(ten.complete_share, 0.95);
  EXPECT_LT(ten.frames, chunks_ten.frames) << "lost frames are re-sent alone, not their whole chunk";
  EXPECT_TRUE(ten.in_order);
  const ChunkDelivery twenty = deliver_keyframes(0.20, true, 4, 0, 0, -1, 0, true);
  EXPECT_GE(twenty.points_share, 0.95);
  // Against a server that does not acknowledge, every frame goes once (nothing is held for re-sends):
  // a keyframe whose head is lost is lost whole, the others lose their lost frames' points (about
  // 0.9 * 0.9 of the points).
  const ChunkDelivery unacked = deliver_keyframes(0.10, false, 3, 0, 0, -1, 0, true);
  EXPECT_EQ(unacked.resent, 0u);
  EXPECT_GT(unacked.points_share, 0.65);
  EXPECT_LT(unacked.points_share, 0.9);
}

TEST(FirmwareServerLink, MeasureChunkDelivery) {
  if (std::getenv("MUITARE_MEASURE_CHUNKS") == nullptr) GTEST_SKIP() << "set MUITARE_MEASURE_CHUNKS=1 to print the figures";
  for (double loss : {0.0, 0.05, 0.10, 0.20}) {
    for (uint16_t ppc : {160, 120, 80, 0}) {  // 0: the keyframe stream
      for (TimeUs nbs : {250'000, 100'000, 50'000}) {
        for (int rounds : {0, 3, 6}) {
          for (TimeUs ack_us : {100'000, 50'000}) {
            if (rounds == 0 && ack_us != 100'000) continue;
            if (ppc == 0 && nbs != 100'000) continue;  // the stream has no ISO-TP wait
            ChunkDelivery sum;
            for (uint32_t seed : {3u, 4u, 5u}) {
              const ChunkDelivery d = deliver_keyframes(loss, rounds > 0, seed, ppc, nbs, rounds, ack_us, ppc == 0);
              sum.points_share += d.points_share / 3;
              sum.complete_share += d.complete_share / 3;
              sum.frames += d.frames / 3;
              sum.resent += d.resent / 3;
            }
            std::printf("loss %.2f ppc %3u nbs %3u ms rounds %d ack %3u ms: points %.3f complete %.3f frames %lu resent %u\n",
                        loss, unsigned(ppc), unsigned(nbs / 1000), rounds, unsigned(ack_us / 1000), sum.points_share,
                        sum.complete_share, static_cast<unsigned long>(sum.frames), sum.resent);
          }
        }
      }
    }
  }
}

}  // namespace
}  // namespace muitare::server

namespace muitare::server {
namespace {

// Hostile or stale KeyframeAcks (another session's, an unknown keyframe's, a malformed frame) are
// counted and change nothing: they do not switch re-sending on either.
TEST(FirmwareServerLink, KeyframeAcksForAnotherSessionOrKeyframeAreIgnored) {
  Rig rig;
  firmware::AgentConfig cfg;
  cfg.node_id = 4;
  cfg.session = 9;
  cfg.auto_start = true;
  ASSERT_EQ(rig.agent.init(cfg, 0), Status::kOk);
  auto intruder = rig.bus.attach();
  intruder->send(protocol::encode(protocol::KeyframeAck{8, 0, 0xFF, 0}, protocol::kServerNode, 4), 0);  // old session
  intruder->send(protocol::encode(protocol::KeyframeAck{9, 12345, 0x01, 0}, protocol::kServerNode, 4), 0);  // unknown id
  can::Frame bad = protocol::encode(protocol::KeyframeAck{9, 0, 0x01, 0}, protocol::kServerNode, 4);
  bad.data[7] |= 0x80;  // reserved bit
  intruder->send(bad, 0);
  rig.run_for(100000);
  const auto& k = rig.agent.counters().keyframe;
  EXPECT_EQ(k.acks_received, 2u);
  EXPECT_EQ(k.acks_ignored, 2u);
  EXPECT_EQ(k.chunks_acked, 0u);
  EXPECT_GE(rig.agent.counters().link.frames_rx_malformed, 1u);
}

}  // namespace
}  // namespace muitare::server
