// A restarted server (tools/hil/sigint-soak's finding, docs/faults.md): the agent keeps running, has
// accepted the old server's paths, stands still (so it makes no keyframe) and numbers nothing the new
// server knows. The new server must get a keyframe of it within a bound and have its paths taken.
// The real firmware core and the real Server on the in-process bus; the robot stands in a box room.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "firmware/core/agent.hpp"
#include "server/app/server.hpp"
#include "shared/bus/mem/mem_bus.hpp"
#include "tests/shared/core/box_room_scan.hpp"

namespace muitare::server {
namespace {

class NullDrive final : public firmware::Drive {
 public:
  void command(float, float) override {}
};

using muitare::testing::box_room_scan;

struct RestartRig {
  bus::MemBus bus;
  std::unique_ptr<bus::MemPort> server_port = bus.attach();
  std::unique_ptr<bus::MemPort> agent_port = bus.attach();
  NullDrive drive;
  firmware::Agent agent{*agent_port, drive};
  std::unique_ptr<Server> server;
  std::vector<LidarPoint> scan = box_room_scan();
  Pose3f pose;  // the robot stands: the simulator's drive is not modelled here
  TimeUs now = 0;

  explicit RestartRig(const ServerConfig& cfg) {
    firmware::AgentConfig ac;
    ac.node_id = 1;
    ac.session = 5;
    EXPECT_EQ(agent.init(ac, 0), Status::kOk);
    server = std::make_unique<Server>(cfg, *server_port);
  }
  // Runs until `until` returns true or `us` passed; true if it did.
  template <typename F>
  bool run_until(TimeUs us, F until) {
    for (const TimeUs end = now + us; now < end; now += 10'000) {
      agent.on_odometry(pose, now);
      if (now % 100'000 == 0) {  // a 10 Hz lidar
        agent.on_scan_chunk(scan.data(), scan.size(), now);
        agent.on_end_of_scan(now);
      }
      bus.advance_to(now);
      agent.step(now);
      if (server) server->step(now);
      if (until()) return true;
    }
    return false;
  }
  void restart_server(const ServerConfig& cfg) {
    server.reset();
    run_until(2'000'000, [] { return false; });  // 2 s without a server: the agent's watchdog stops it
    server = std::make_unique<Server>(cfg, *server_port);
  }
};

// Returns the seconds the new server waited for its first keyframe of the agent (or none within 15 s),
// and whether the agent then took one of its paths.
struct AfterRestart {
  bool keyframe = false;
  double keyframe_after_s = 0;
  bool path_taken = false;
};

AfterRestart restart_and_watch(const ServerConfig& cfg) {
  RestartRig rig(cfg);
  EXPECT_TRUE(rig.run_until(10'000'000, [&] { return rig.agent.counters().follower.paths_accepted > 0; }))
      << "the first server plans for the agent and its path is taken";
  rig.run_until(3'000'000, [] { return false; });  // standing, following: no more keyframes
  const uint32_t made_before = rig.agent.counters().keyframe.made;
  rig.restart_server(cfg);
  EXPECT_EQ(rig.agent.counters().keyframe.made, made_before) << "a standing agent with a path makes none by itself";
  const uint32_t accepted_before = rig.agent.counters().follower.paths_accepted;
  const TimeUs restarted = rig.now;
  AfterRestart a;
  a.keyframe = rig.run_until(15'000'000, [&] { return rig.server->stats().keyframes > 0; });
  a.keyframe_after_s = static_cast<double>(rig.now - restarted) * 1e-6;
  if (a.keyframe) a.path_taken = rig.run_until(3'000'000, [&] { return rig.agent.counters().follower.paths_accepted > accepted_before; });
  return a;
}

TEST(ServerRestart, ANewServerGetsAKeyframeOfAStandingAgentAndItsPathsAreTaken) {
  ServerConfig cfg;
  cfg.strategy = Strategy::kTare;  // one agent, no merging: the exchange is what is tested
  const AfterRestart a = restart_and_watch(cfg);
  ASSERT_TRUE(a.keyframe) << "no keyframe in 15 s after the restart";
  std::printf("first keyframe %.2f s after the restart\n", a.keyframe_after_s);
  EXPECT_LE(a.keyframe_after_s, cfg.unheard_start_s + 1.0) << "kStart after unheard_start_s, a keyframe at the next scan";
  EXPECT_GE(a.keyframe_after_s, cfg.unheard_start_s - 1.0) << "and not before: the rule waits (a normal run never needs it)";
  EXPECT_TRUE(a.path_taken) << "the new server numbers its paths from 1: the agent must take them";
}

// The same without the rule: the new server waits in vain (the stall sigint-soak found).
TEST(ServerRestart, WithoutTheRuleTheNewServerGetsNothing) {
  ServerConfig cfg;
  cfg.strategy = Strategy::kTare;
  cfg.unheard_start_s = 0;
  const AfterRestart a = restart_and_watch(cfg);
  EXPECT_FALSE(a.keyframe);
}

}  // namespace
}  // namespace muitare::server
