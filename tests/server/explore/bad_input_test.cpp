// Hostile and degenerate input: empty maps, no agents, unknown or NaN poses, agents without traversable
// ground, disconnected worlds, unreachable goals. A clear status, a safe (empty) plan, no crash.
#include <gtest/gtest.h>

#include <limits>

#include "server/explore/submap_planner.hpp"
#include "synthetic_world.hpp"

namespace muitare::explore {
namespace {

Eigen::Isometry3d at(const Eigen::Vector3d& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = p;
  return T;
}

TEST(BadInput, NoAgentsAndEmptyMap) {
  SubmapPlanner p;
  const PlanResult r = p.plan(0, {}, PlanMode::kCooperative);
  EXPECT_TRUE(r.agents.empty());
  EXPECT_FALSE(r.exploration_complete);
  EXPECT_FALSE(r.message.empty());
  const std::vector<AgentId> ids{1};
  p.set_agent_position(1, {0, 0, 1});
  const PlanResult e = p.plan(0, ids, PlanMode::kCooperative);
  ASSERT_EQ(e.agents.size(), 1u);
  EXPECT_EQ(e.agents[0].status, AgentStatus::kNoTraversableNeighbourhood);
  EXPECT_TRUE(e.agents[0].path_M.empty());
  EXPECT_FALSE(e.message.empty());
}

TEST(BadInput, UnknownAndNaNPoses) {
  SubmapPlanner p;
  p.add_scan(1, at({0, 0, 1}), {});
  p.set_agent_position(1, {0, 0, 1});
  p.set_agent_position(2, {std::numeric_limits<double>::quiet_NaN(), 0, 1});
  const std::vector<AgentId> ids{1, 2, 3};
  const PlanResult r = p.plan(0, ids, PlanMode::kIndependent);
  ASSERT_EQ(r.agents.size(), 3u);
  EXPECT_NE(r.agents[0].status, AgentStatus::kNoTraversableNeighbourhood);
  EXPECT_EQ(r.agents[1].status, AgentStatus::kNoPose);  // never had a finite pose
  EXPECT_EQ(r.agents[2].status, AgentStatus::kNoPose);
  p.set_agent_position(1, {std::numeric_limits<double>::infinity(), 0, 1});
  const PlanResult r2 = p.plan(1, ids, PlanMode::kCooperative);
  EXPECT_EQ(r2.agents[0].status, AgentStatus::kInvalidPose);
  EXPECT_TRUE(r2.agents[0].path_M.empty());
  Eigen::Isometry3d nan_pose = at({0, 0, 1});
  nan_pose.linear()(0, 0) = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Eigen::Vector3f> pts{{5, 0, 0}};
  p.add_scan(1, nan_pose, pts);
  EXPECT_GE(p.scan_points_dropped(), 1u);
}

TEST(BadInput, AgentOnAPillarHasNoTraversableNeighbourhood) {
  test::SyntheticWorld world = test::SyntheticWorld::rooms(20, 20, 1, 1);
  SubmapPlanner p;
  test::Lidar lidar;
  const Eigen::Isometry3d T = at({10, 10, 1});
  p.add_scan(1, T, world.scan(T, lidar, 12, nullptr));
  p.set_agent_position(1, {10, 10, 1});
  p.set_agent_position(2, {10, 10, 40});  // high above: no ground within reach
  const std::vector<AgentId> ids{1, 2};
  const PlanResult r = p.plan(0, ids, PlanMode::kCooperative);
  EXPECT_EQ(r.agents[0].status, AgentStatus::kExploring);
  EXPECT_FALSE(r.agents[0].path_M.empty());
  EXPECT_EQ(r.agents[1].status, AgentStatus::kNoTraversableNeighbourhood);
  EXPECT_TRUE(r.agents[1].path_M.empty());
}

// Two rooms without a door: the far room's cells cannot be reached; they are reported, not routed, and the
// explorable part still completes.
TEST(BadInput, DisconnectedRoomIsUnreachableNotBlocking) {
  test::SyntheticWorld world = test::SyntheticWorld::rooms(30, 14, 1, 1);
  test::Box wall;
  wall.center = {15, 7, 1.5};
  wall.half = {0.1, 7, 1.5};
  world.boxes.push_back(wall);
  test::RunOptions o;
  o.starts = {{3, 3, 0}, {5, 3, 0}};
  o.max_time_s = 300;
  // The planner learns of the other room's surface from a scan "from" the other side (as after a merge).
  const test::RunResult r = test::run_exploration(world, o);
  EXPECT_TRUE(r.complete);
  EXPECT_EQ(r.wall_crossings, 0);
  SubmapPlanner p;
  test::Lidar lidar;
  for (const Eigen::Vector3d& s : {Eigen::Vector3d(7, 7, 1), Eigen::Vector3d(23, 7, 1)}) {
    p.add_scan(1, at(s), world.scan(at(s), lidar, 12, nullptr));
  }
  p.set_agent_position(1, {7, 7, 1});
  const std::vector<AgentId> ids{1};
  const PlanResult pr = p.plan(0, ids, PlanMode::kCooperative);
  EXPECT_EQ(pr.agents[0].status, AgentStatus::kExploring);
  const PathResult path = p.plan_path({7, 7, 1}, {23, 7, 1});
  EXPECT_FALSE(path.found);
  EXPECT_FALSE(path.message.empty());
  const PathResult nan = p.plan_path({std::numeric_limits<double>::quiet_NaN(), 0, 0}, {23, 7, 1});
  EXPECT_FALSE(nan.found);
  const PathResult ok = p.plan_path({7, 7, 1}, {9, 3, 1});
  EXPECT_TRUE(ok.found);
  EXPECT_GE(ok.length_m, 4.0);
}

TEST(Replay, SameKeyframesGiveTheSamePlan) {
  test::SyntheticWorld world = test::SyntheticWorld::rooms(30, 20, 2, 1);
  test::Lidar lidar;
  std::vector<std::pair<Eigen::Isometry3d, std::vector<Eigen::Vector3f>>> frames;
  for (double x = 3; x < 12; x += 1.5) {
    const Eigen::Isometry3d T = at({x, 4, 1});
    frames.emplace_back(T, world.scan(T, lidar, 12, nullptr));
  }
  auto plan_after_replay = [&] {
    SubmapPlanner p;
    for (const auto& [T, pts] : frames) p.add_scan(1, T, pts);
    p.set_agent_position(1, {12, 4, 1});
    const std::vector<AgentId> ids{1};
    return p.plan(0, ids, PlanMode::kCooperative);
  };
  const PlanResult a = plan_after_replay(), b = plan_after_replay();
  ASSERT_EQ(a.agents.size(), 1u);
  ASSERT_FALSE(a.agents[0].path_M.empty());
  ASSERT_EQ(a.agents[0].path_M.size(), b.agents[0].path_M.size());
  for (size_t i = 0; i < a.agents[0].path_M.size(); ++i) EXPECT_EQ(a.agents[0].path_M[i], b.agents[0].path_M[i]);
}

TEST(Completion, AgentsReturnToTheirStart) {
  const test::SyntheticWorld world = test::SyntheticWorld::rooms(20, 14, 1, 1);
  test::RunOptions o;
  o.starts = {{3, 3, 0}};
  o.max_time_s = 200;
  o.stop_when_complete = false;
  const test::RunResult r = test::run_exploration(world, o);
  EXPECT_TRUE(r.complete);
  EXPECT_GE(r.coverage, 0.95);
  ASSERT_EQ(r.final_positions.size(), 1u);
  EXPECT_LT((r.final_positions[0] - o.starts[0]).head<2>().norm(), 2.0);
}

}  // namespace
}  // namespace muitare::explore
