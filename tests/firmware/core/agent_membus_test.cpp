// The Agent on the in-process MemBus (bit timing, arbitration, queues), as the simulator runs it:
// keyframes reach a protocol server on the same bus, a path is followed, and the agent's traffic
// stays within its bandwidth budget as the bus itself measures it.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "firmware/core/agent.hpp"
#include "shared/bus/mem/mem_bus.hpp"
#include "tests/firmware/support/fake_bus.hpp"

namespace muitare::firmware {
namespace {

struct Unicycle : Drive {
  float v = 0, w = 0;
  void command(float fv, float fw) override {
    v = fv;
    w = fw;
  }
};

TEST(AgentOnMemBus, KeyframesPathAndBandwidthAsTheBusSeesThem) {
  bus::MemBus mem;
  auto agent_port = mem.attach();
  auto server_port = mem.attach();
  testing::FakeServer server(*server_port);
  Unicycle drive;
  auto agent = std::make_unique<Agent>(*agent_port, drive);
  AgentConfig cfg;
  cfg.node_id = 2;
  cfg.session = 9;
  cfg.auto_start = true;
  cfg.keyframe.min_distance_m = 0.5f;
  cfg.link.bandwidth_bytes_per_s = 8000;
  ASSERT_EQ(agent->init(cfg, 0), Status::kOk);

  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-20.0f, 20.0f);
  std::vector<LidarPoint> scan(6000);
  for (auto& p : scan) p = LidarPoint{u(rng), u(rng), u(rng) * 0.1f, 0, 0, 0};

  float x = 0, y = 0, yaw = 0;
  bool path_sent = false;
  const TimeUs end = 12'000'000;
  for (TimeUs now = 0; now <= end; now += 1000) {
    mem.advance_to(now);
    x += drive.v * 0.001f * std::cos(yaw);
    y += drive.v * 0.001f * std::sin(yaw);
    yaw += drive.w * 0.001f;
    if (now % 10000 == 0) {
      Pose3f p;
      p.t = Vec3f{x, y, 0};
      p.q = Quatf{std::cos(yaw / 2), 0, 0, std::sin(yaw / 2)};
      agent->on_odometry(p, now);
    }
    if (now % 100000 == 0) {
      for (size_t i = 0; i < scan.size(); i += 256) agent->on_scan_chunk(scan.data() + i, std::min<size_t>(256, scan.size() - i), now);
      agent->on_end_of_scan(now);
    }
    if (!path_sent && now == 100000) {
      protocol::Path p;
      p.agent = 2;
      p.session = 9;
      p.sequence = 1;
      p.waypoint_count = 3;
      p.waypoints[0] = {0, 0, 0, 0};
      p.waypoints[1] = {6, 0, 0, 0};
      p.waypoints[2] = {6, 4, 0, 0};
      ASSERT_EQ(server.send_path(p, now), Status::kOk);
      path_sent = true;
    }
    agent->step(now);
    server.pump(now);
  }
  const AgentCounters& c = agent->counters();
  EXPECT_EQ(c.follower.paths_completed, 1u);
  EXPECT_NEAR(x, 6.0f, 0.25f);
  EXPECT_NEAR(y, 4.0f, 0.25f);
  EXPECT_GE(c.keyframe.made, 10u);
  EXPECT_GE(c.keyframe.sent, 5u);
  EXPECT_EQ(c.link.isotp_errors, 0u);
  size_t received = 0;
  for (auto& ch : server.chunks) received += ch.bytes;
  EXPECT_EQ(received, c.keyframe.bytes_sent);
  // Keyframe payload within rate x time + burst; the bus counts all the agent's data bytes (plus
  // ISO-TP PCI and padding, heartbeats, acks, which the budget does not cover).
  EXPECT_LE(c.keyframe.bytes_sent, 8000u * 12u + cfg.link.burst_bytes);
  const double kbps = static_cast<double>(agent_port->stats().tx_payload_bytes) / 12.0 / 1000.0;
  EXPECT_LT(kbps, 8.0 * 1.15 + 0.5);
  RecordProperty("agent_bus_kB_per_s", std::to_string(kbps));
}

}  // namespace
}  // namespace muitare::firmware
