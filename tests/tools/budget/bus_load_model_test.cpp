// The bus load model behind bench-budget (tools/budget/model): frames per keyframe chunk as ISO-TP
// makes them, linear in the number of agents, classic costlier than FD, worst-case stuffing an upper
// bound, and the agent count that fits a ceiling.
#include <gtest/gtest.h>

#include "shared/protocol/isotp.hpp"
#include "shared/protocol/keyframe_codec.hpp"
#include "tools/budget/model/bus_load_model.hpp"

namespace {

using namespace muitare;
using namespace muitare::budget;

TEST(BusLoadModel, KeyframeChunkIsIsoTpDataFramesPlusOneFlowControl) {
  BusTrafficConfig cfg;
  const size_t bytes = protocol::keyframe_chunk_bytes(cfg.points_per_chunk);
  const BusLoad fd = bus_load(cfg, 1);
  EXPECT_EQ(fd.per_agent.chunk_bytes, bytes);
  // Block size 0: the receiver sends a single flow-control frame after the first frame.
  EXPECT_EQ(fd.per_agent.frames_per_chunk, protocol::isotp::frames_for(bytes, 64) + 1);
  cfg.classic = true;
  const BusLoad classic = bus_load(cfg, 1);
  EXPECT_EQ(classic.per_agent.frames_per_chunk, protocol::isotp::frames_for(bytes, 8) + 1);
}

TEST(BusLoadModel, LoadIsLinearInAgentsAndZeroWithoutAgents) {
  BusTrafficConfig cfg;
  const double one = bus_load(cfg, 1).load_percent;
  EXPECT_GT(one, 0.0);
  EXPECT_NEAR(bus_load(cfg, 3).load_percent, 3 * one, 1e-9);
  EXPECT_EQ(bus_load(cfg, 0).load_percent, 0.0);
  EXPECT_EQ(bus_load(cfg, -2).load_percent, 0.0);
}

TEST(BusLoadModel, KeyframeStreamDominatesAndScalesWithTheBudget) {
  BusTrafficConfig cfg;
  cfg.keyframe_bytes_per_s = 0;
  const BusLoad idle = bus_load(cfg, 1);
  EXPECT_EQ(idle.per_agent.keyframe_ns, 0.0);
  EXPECT_GT(idle.per_agent.pose_ns, 0.0);
  EXPECT_GT(idle.per_agent.heartbeat_ns, 0.0);
  EXPECT_GT(idle.per_agent.path_ns, 0.0);
  EXPECT_LT(idle.load_percent, 2.0);  // pose, heartbeat and path alone are a small share
  cfg.keyframe_bytes_per_s = 20000;
  const double at20 = bus_load(cfg, 1).per_agent.keyframe_ns;
  cfg.keyframe_bytes_per_s = 40000;
  const BusLoad full = bus_load(cfg, 1);
  EXPECT_NEAR(full.per_agent.keyframe_ns, 2 * at20, 1e-6);
  EXPECT_GT(full.per_agent.keyframe_ns, 5 * idle.per_agent.total_ns());
  // 40 kB/s of payload takes more than 40 kB/s of data-phase time: headers, CRC, padding, flow control.
  EXPECT_GT(full.per_agent.keyframe_ns, 40000.0 * 8 / 5e6 * 1e9);
}

TEST(BusLoadModel, ClassicCostsMoreThanFdAndExactStuffingLessThanWorstCase) {
  BusTrafficConfig fd;
  BusTrafficConfig classic = fd;
  classic.classic = true;
  EXPECT_GT(bus_load(classic, 1).load_percent, 3 * bus_load(fd, 1).load_percent);
  BusTrafficConfig exact = fd;
  exact.stuffing = bus::StuffingModel::kExact;
  EXPECT_LE(bus_load(exact, 1).load_percent, bus_load(fd, 1).load_percent);
  EXPECT_GT(bus_load(exact, 1).load_percent, 0.8 * bus_load(fd, 1).load_percent);
}

TEST(BusLoadModel, FasterDataPhaseLowersTheLoad) {
  BusTrafficConfig slow;
  slow.rates.data_bps = 2000000;
  BusTrafficConfig fast;
  fast.rates.data_bps = 8000000;
  EXPECT_GT(bus_load(slow, 1).load_percent, bus_load(fast, 1).load_percent);
}

TEST(BusLoadModel, MaxAgentsWithinACeiling) {
  BusTrafficConfig cfg;
  const double one = bus_load(cfg, 1).load_percent;
  const int n = max_agents_within(cfg, 50.0);
  EXPECT_GE(n, 1);
  EXPECT_LE(n * one, 50.0);
  EXPECT_GT((n + 1) * one, 50.0);
  EXPECT_EQ(max_agents_within(cfg, one * 0.5), 0);
  EXPECT_EQ(max_agents_within(cfg, -1.0), 0);
  EXPECT_EQ(max_agents_within(cfg, one), 1);  // exactly one agent's share fits one agent
}

}  // namespace
