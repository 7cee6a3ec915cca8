// muitare-merge's replay core on a candump log written here: two agents' keyframes, chunked and sent
// over ISO-TP to a server endpoint whose flow control is logged too, as `candump -l` would record it.
#include <gtest/gtest.h>

#include <sstream>

#include "shared/bus/text/frame_text.hpp"
#include "shared/protocol/isotp.hpp"
#include "shared/protocol/keyframe_codec.hpp"
#include "tests/server/merge/scenario.hpp"
#include "tools/merge-replay/replay.hpp"

namespace muitare {
namespace {

// Collects what an endpoint sends.
class CapturePort : public can::Port {
 public:
  std::vector<can::Frame> sent;
  can::SendResult send(const can::Frame& f, TimeUs) override {
    sent.push_back(f);
    return can::SendResult::kSent;
  }
  can::ReceiveResult receive(can::Frame&, TimeUs*) override { return can::ReceiveResult::kEmpty; }
  const can::PortCounters& counters() const override { return counters_; }

 private:
  can::PortCounters counters_;
};

struct LogWriter {
  std::ostringstream log;
  TimeUs now = 1'000'000;
  void write(const can::Frame& f) {
    char buf[256];
    bus::format_log_line(now, "can0", f, buf, sizeof buf);
    log << buf << "\n";
  }
};

// Sends one keyframe as chunks from `agent` to the server, logging both directions.
void send_keyframe(const server::Keyframe& kf, LogWriter& w) {
  protocol::isotp::Config cfg;
  protocol::isotp::Endpoint<1, 4096> agent(kf.agent, cfg);
  protocol::isotp::Endpoint<protocol::kMaxAgents, 16384, 64> server(protocol::kServerNode, cfg);
  const size_t n = kf.points_S.size();
  const uint16_t chunks = protocol::keyframe_chunks_for(n);
  for (uint16_t c = 0; c < chunks; ++c) {
    protocol::KeyframeChunkHeader h;
    h.agent = kf.agent;
    h.session = static_cast<uint16_t>(kf.session);
    h.keyframe_id = kf.id;
    h.chunk_index = c;
    h.chunk_count = chunks;
    h.stamp_us = static_cast<uint64_t>(kf.stamp_s * 1e6);
    const Eigen::Quaterniond q(kf.T_A_S.linear());
    const Eigen::Vector3d t = kf.T_A_S.translation();
    h.T_A_S.t = {static_cast<float>(t.x()), static_cast<float>(t.y()), static_cast<float>(t.z())};
    h.T_A_S.q = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
    std::vector<Vec3f> pts;
    for (size_t i = c * protocol::kMaxPointsPerChunk; i < std::min(n, (c + 1) * protocol::kMaxPointsPerChunk); ++i) {
      pts.push_back({kf.points_S[i].x(), kf.points_S[i].y(), kf.points_S[i].z()});
    }
    std::vector<uint8_t> bytes(protocol::kMaxKeyframeChunkBytes);
    const auto len = protocol::encode_keyframe_chunk(h, pts.data(), pts.size(), bytes.data(), bytes.size());
    ASSERT_TRUE(len.ok());
    ASSERT_EQ(agent.send(protocol::kServerNode, bytes.data(), *len, w.now), Status::kOk);
    for (int guard = 0; guard < 10000 && agent.tx_busy(protocol::kServerNode); ++guard) {
      CapturePort ap, sp;
      agent.step(w.now, ap);
      for (const auto& f : ap.sent) {
        w.write(f);
        server.on_frame(f, w.now);
      }
      server.step(w.now, sp);
      for (const auto& f : sp.sent) {
        w.write(f);
        agent.on_frame(f, w.now);
      }
      protocol::isotp::RxMessage m;
      while (server.next_message(m)) server.release(m.peer);
      w.now += 200;
    }
    ASSERT_FALSE(agent.tx_busy(protocol::kServerNode));
  }
}

TEST(MergeReplay, ReplaysACandumpLogIntoOneSubmap) {
  // Agent 2 drives 28 m of agent 1's lane: enough overlap to merge at once.
  const auto world = test::overlap_scenario().world;
  std::mt19937 rng(3);
  test::Lidar lidar;
  LogWriter w;
  std::vector<test::ScriptedAgent> agents(2);
  agents[0].id = 1;
  agents[0].T_W_A = test::planar(5, 5, 0);
  agents[0].route_W = {{35, 5}};
  agents[1].id = 2;
  agents[1].T_W_A = test::planar(33, 5, 3.14159);
  agents[1].route_W = {{5, 5}};
  for (auto& a : agents) {
    a.session = 1;  // protocol sessions are boot ids, nonzero
    a.pos_W = a.T_W_A.translation().head<2>();
    a.yaw_W = std::atan2(a.T_W_A.linear()(1, 0), a.T_W_A.linear()(0, 0));
  }
  double t = 0;
  for (int step = 0; step < 70; ++step, t += 0.5) {
    for (auto& a : agents) {
      a.step(0.5, nullptr);
      if (a.keyframe_due()) send_keyframe(a.make_keyframe(world, lidar, t, rng), w);
    }
    w.now += 500'000;
  }
  std::string text = w.log.str();
  text += "this line is not a candump line\n";
  std::istringstream in(text);
  const auto r = tools::replay_log(in, server::merge::MergeConfig{});
  EXPECT_EQ(r.bad_lines, 1u);
  EXPECT_GT(r.keyframes, 20u);
  EXPECT_EQ(r.keyframes_partial, 0u);
  EXPECT_EQ(r.stats.keyframes_accepted, r.keyframes);
  ASSERT_EQ(r.submaps.size(), 1u);
  ASSERT_EQ(r.submaps[0].members.size(), 2u);
  const Eigen::Isometry3d truth = agents[0].T_W_A.inverse() * agents[1].T_W_A;
  for (const auto& m : r.submaps[0].members) {
    if (m.segment.agent == 2) {
      EXPECT_LT((m.T_M_A.translation() - truth.translation()).norm(), 0.2);
    }
  }
}

TEST(MergeReplay, GarbageLogGivesCountsNotCrashes) {
  std::istringstream in("(1.000000) can0 123#\n(x) y z\n\n(2.0) can0 18FF0001##1" + std::string(200, 'F') + "\n");
  const auto r = tools::replay_log(in, server::merge::MergeConfig{});
  EXPECT_EQ(r.keyframes, 0u);
  EXPECT_GE(r.bad_lines, 2u);
  EXPECT_TRUE(r.submaps.empty());
}

}  // namespace
}  // namespace muitare
