// muitare-merge's replay core on a candump log written here: two agents' keyframes, chunked and sent
// over ISO-TP to a server endpoint whose flow control is logged too, as `candump -l` would record it.
#include <gtest/gtest.h>

#include <sstream>

#include "shared/bus/text/frame_text.hpp"
#include "shared/protocol/isotp.hpp"
#include "shared/protocol/keyframe_codec.hpp"
#include "tests/server/merge/scenario.hpp"
#include "tools/merge-replay/replay.hpp"
#include "tools/merge-replay/truth.hpp"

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

// The replay's judge on constructed times: robot 2 shoved 1.6 m at 8 s (its odometry does not see it),
// the merge aligning the maps as observed after it. Judged at the overlap: right; at the start: wrong.
// Truth on CLOCK_REALTIME like `muitare-sim hil`'s file; the log on the same clock.
TEST(MergeReplayJudge, AShovedMapMergedAsObservedIsRightAtTheOverlap) {
  const double t0 = 1.8e9;
  auto yaw_pose = [](double x, double y, double yaw) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(x, y, 0);
    return T;
  };
  const Eigen::Isometry3d T_W_A1 = yaw_pose(0, 0, 0), T_W_A2 = yaw_pose(0, 5, 0.5);
  const Eigen::Isometry3d shove = yaw_pose(0, 1.6, 0);  // in A2: W_2 after = T_W_A2 * shove
  tools::ReplayTruth truth;
  truth.T_W_A[1] = T_W_A1;
  truth.T_W_A[2] = T_W_A2;
  truth.trajectories.emplace();
  tools::ReplayResult r;
  r.log_start_s = t0;
  const server::SegmentId s1{1, 1}, s2{2, 1};
  // Both drive along y = 0 of the world at 0.5 m/s, truth at 5 Hz, odometry at 10 Hz, keyframes each 2 s.
  for (int k = 0; k <= 600; ++k) {
    const double t = k * 0.1;
    const Eigen::Isometry3d G(yaw_pose(0.5 * t, 0, 0));
    const Eigen::Isometry3d W2 = t >= 8.0 ? T_W_A2 * shove : T_W_A2;
    if (k % 2 == 0)
      for (int node : {1, 2})
        truth.trajectories->trajectories[node].push_back({t0 + t, 0.5 * t, 0, 0, 0});
    r.segment_times[s1].odometry.add(t0 + t, T_W_A1.inverse() * G);
    r.segment_times[s2].odometry.add(t0 + t, W2.inverse() * G);
    if (k % 20 == 0) {
      r.segment_times[s1].keyframes.emplace_back(t0 + t + 0.3, (T_W_A1.inverse() * G).translation());
      r.segment_times[s2].keyframes.emplace_back(t0 + t + 0.3, (W2.inverse() * G).translation());
    }
  }
  const Eigen::Isometry3d T_est = T_W_A1.inverse() * T_W_A2 * shove * yaw_pose(0.1, 0.05, 0.005);
  const auto j = tools::judge_replayed(r, truth, s1, s2, T_est, t0 + 60);
  ASSERT_TRUE(j.overlap.has_value());
  ASSERT_TRUE(j.start.has_value());
  EXPECT_STREQ(j.judged(), "overlap");
  EXPECT_FALSE(j.overlap->error.wrong);
  EXPECT_LT(j.overlap->error.trans_err_m, 0.3);
  EXPECT_TRUE(j.start->wrong);
  // A quarter-turn alias is wrong either way.
  const auto alias = tools::judge_replayed(r, truth, s1, s2, yaw_pose(15, -15, M_PI / 2) * T_est, t0 + 60);
  ASSERT_TRUE(alias.overlap.has_value());
  EXPECT_TRUE(alias.overlap->error.wrong);
  // A truth on another clock (a simulation run's log against `muitare-merge-truth`'s starts) or without
  // trajectories: the start judgement only, said so.
  truth.trajectories.reset();
  const auto start_only = tools::judge_replayed(r, truth, s1, s2, T_est, t0 + 60);
  EXPECT_FALSE(start_only.overlap.has_value());
  EXPECT_STREQ(start_only.judged(), "start");
}

TEST(MergeReplayJudge, TruthWithTrajectoriesIsKeptWithoutItStartsOnly) {
  std::string why;
  const auto with = tools::parse_replay_truth(
      R"({"clock":"unix","robots":[{"node":1,"start":{"x":1,"y":2,"z":0,"yaw":0},)"
      R"("trajectory":[{"t_unix_s":10,"x":1,"y":2,"z":0,"yaw":0}]}]})",
      &why);
  ASSERT_TRUE(with.has_value()) << why;
  EXPECT_TRUE(with->trajectories.has_value());
  const auto without = tools::parse_replay_truth(R"({"robots":[{"node":1,"start":{"x":1,"y":2,"z":0,"yaw":0}}]})", &why);
  ASSERT_TRUE(without.has_value()) << why;
  EXPECT_FALSE(without->trajectories.has_value());
  // A hostile trajectory (not numbers) leaves the start judgement, never a crash.
  const auto bad = tools::parse_replay_truth(
      R"({"robots":[{"node":1,"start":{"x":1,"y":2,"z":0,"yaw":0},"trajectory":[{"t_unix_s":"x"}]}]})", &why);
  ASSERT_TRUE(bad.has_value());
  EXPECT_FALSE(bad->trajectories.has_value());
}

}  // namespace
}  // namespace muitare
