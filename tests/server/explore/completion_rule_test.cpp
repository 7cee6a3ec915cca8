// The completion rule (docs/explore.md, session 5): targets are given up only after scans taken at the
// viewpoints chosen for them left them unresolved; a visit is judged on the scan from there (or a bounded
// wait when the agent stands); given-up frontiers leave their cell; a cell is never exhausted as a whole.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "server/explore/global/global_planner.hpp"
#include "server/explore/progress/visit_ledger.hpp"
#include "server/explore/submap_planner.hpp"
#include "server/explore/world/world_model.hpp"

namespace muitare::explore {
namespace {

const TargetRef kWallVoxel{false, 7};
const TargetRef kFrontier{true, 12345};

TEST(VisitLedger, AViewpointIsTriedOnlyByAScanTakenThere) {
  VisitLedger l;
  l.choose_viewpoint(1, {10, 0, 0}, {kWallVoxel, kFrontier}, 0.0);
  l.add_scan(1, {5, 0, 0});    // too far
  l.add_scan(2, {10, 0, 0});   // another agent's scan
  l.add_scan(1, {10, 0, 2});   // another floor
  std::map<AgentId, Eigen::Vector3f> agents{{1, {5, 0, 0}}};
  VisitLedger::Judged j = l.judge(1.0, agents);
  EXPECT_TRUE(j.tried.empty());
  EXPECT_EQ(j.by_scan, 0);
  l.add_scan(1, {9.2f, 0.5f, 0.1f});  // within 1.5 m
  j = l.judge(2.0, agents);
  ASSERT_EQ(j.tried.size(), 2u);
  EXPECT_EQ(j.by_scan, 1);
  // Visited: forgotten, a second scan there is no second visit unless the point is chosen again.
  l.add_scan(1, {10, 0, 0});
  EXPECT_TRUE(l.judge(3.0, agents).tried.empty());
  EXPECT_EQ(l.count_attempt(kWallVoxel), 1);
  EXPECT_EQ(l.count_attempt(kWallVoxel), 2);
  EXPECT_EQ(l.attempts(kFrontier), 0);
}

TEST(VisitLedger, AScanFromBeforeTheChoiceDoesNotCount) {
  VisitLedger l;
  std::map<AgentId, Eigen::Vector3f> agents{{1, {0, 0, 0}}};
  l.add_scan(1, {10, 0, 0});
  l.judge(1.0, agents);  // the planner integrates scans, then chooses
  l.choose_viewpoint(1, {10, 0, 0}, {kWallVoxel}, 1.0);
  EXPECT_TRUE(l.judge(2.0, agents).tried.empty());
}

TEST(VisitLedger, StandingWithoutAScanCountsOnlyAfterTheWait) {
  VisitLedgerConfig c;
  c.scan_wait_s = 4;
  VisitLedger l(c);
  l.choose_viewpoint(1, {10, 0, 0}, {kWallVoxel}, 0.0);
  std::map<AgentId, Eigen::Vector3f> agents{{1, {10.5f, 0, 0}}};
  EXPECT_EQ(l.pending(agents), 1);  // completion must wait for this scan
  EXPECT_TRUE(l.judge(1.0, agents).tried.empty());
  EXPECT_TRUE(l.judge(4.0, agents).tried.empty());
  const VisitLedger::Judged j = l.judge(5.0, agents);
  EXPECT_EQ(j.standing, 1);
  EXPECT_EQ(j.tried.size(), 1u);
  EXPECT_EQ(l.pending(agents), 0);
}

TEST(VisitLedger, AnchorsMarkTheirCellVisited) {
  VisitLedger l;
  l.choose_anchor(2, {0, 0, 0}, 99, 0.0);
  l.choose_anchor(2, {0.2f, 0, 0}, 99, 1.0);  // the same cell's anchor moved a little: one record
  l.add_scan(2, {0.5f, 0.5f, 0});
  const VisitLedger::Judged j = l.judge(2.0, {});
  ASSERT_EQ(j.cells.size(), 1u);
  EXPECT_EQ(j.cells[0].cell, 99u);
  EXPECT_FALSE(l.cell_visited(99));  // visited is not settled: the planner decides
  l.settle(99, j.cells[0].anchor);
  EXPECT_TRUE(l.cell_visited(99));
  EXPECT_TRUE(l.cell_visited_at(99, {0.5f, 0, 0}));
  EXPECT_FALSE(l.cell_visited_at(99, {5, 0, 0}));  // the anchor moved: the map grew towards it
  EXPECT_FALSE(l.cell_visited(98));
}

TEST(VisitLedger, HostileInputIsIgnored) {
  VisitLedger l;
  const float nan = std::nanf("");
  l.choose_viewpoint(1, {nan, 0, 0}, {kWallVoxel}, 0.0);
  l.choose_viewpoint(1, {1e30f, 0, 0}, {kWallVoxel}, 0.0);
  l.choose_viewpoint(1, {0, 0, 0}, {}, 0.0);  // no targets: nothing to judge
  l.add_scan(1, {nan, nan, nan});
  l.add_scan(1, {0, 0, 0});
  const VisitLedger::Judged j = l.judge(1.0, {{1, {nan, 0, 0}}});
  EXPECT_TRUE(j.tried.empty());
  EXPECT_EQ(j.by_scan, 0);
}

// --- The planner on a constructed scene --------------------------------------------------------------

Eigen::Isometry3d sensor_at(double x, double y) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, 0.72);
  return T;
}

// A closed 20 x 20 m room (floor z = 0, walls 2.5 m high on x = 0, x = 20, y = 0, y = 20) as a scan from
// `sensor`: all of the floor, the wall points within 12 m (so they are covered) and, when `patch`, a 3 x 2 m
// patch of the wall x = 20 (y 9-12, z 0.5-2.5) whatever its range.
std::vector<Eigen::Vector3f> room_scan(const Eigen::Isometry3d& T_M_S, bool patch) {
  std::vector<Eigen::Vector3f> pts;
  const Eigen::Vector3d o = T_M_S.translation();
  auto add = [&](const Eigen::Vector3d& p) { pts.push_back((T_M_S.inverse() * p).cast<float>()); };
  for (double x = 0.25; x < 20; x += 0.25)
    for (double y = 0.25; y < 20; y += 0.25)
      if ((Eigen::Vector3d(x, y, 0) - o).norm() > 0.6) add({x, y, 0});
  for (double t = 0; t <= 20; t += 0.25)
    for (double z = 0.1; z <= 2.5; z += 0.25)
      for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, t, z), Eigen::Vector3d(20, t, z), Eigen::Vector3d(t, 0, z),
                                       Eigen::Vector3d(t, 20, z)}) {
        const bool in_patch = p.x() == 20 && p.y() >= 9 && p.y() <= 12 && p.z() >= 0.5;
        if (in_patch ? patch : (p - o).norm() <= 11.5) add(p);
      }
  return pts;
}

// The agent at ground position `pos` scans the room (the patch in it when `patch`) and reports its position.
void scan_from(SubmapPlanner& planner, const Eigen::Vector3d& pos, bool patch) {
  const Eigen::Isometry3d T = sensor_at(pos.x(), pos.y());
  planner.add_scan(1, T, room_scan(T, patch));
  planner.set_agent_position(1, pos + Eigen::Vector3d(0, 0, 0.72));
}

ExploreConfig scene_config() {
  ExploreConfig c;
  c.completion_rule = CompletionRule::kTargetVisits;
  // room_scan holds all of the floor but only the walls within 11.5 m (so that only the patch is uncovered),
  // which no lidar gives: a scan that hits the floor at a wall's foot hits the wall above it too. The
  // stale-obstacle rule (off by default) would take the walls left out for misplaced points and open them.
  c.stale_obstacle_scans = 0;
  c.align_grid_to_walls = false;
  c.global_max_iterations = 50;
  c.global_time_limit_ms = 60000;
  c.on_complete = CompletionBehaviour::kStop;
  return c;
}

// Moves the agent up to `step` metres along the plan's path (the first waypoints), returns the new position.
Eigen::Vector3d follow(const AgentPlan& ap, const Eigen::Vector3d& from, double step) {
  Eigen::Vector3d p = from;
  double left = step;
  for (const Eigen::Vector3d& w : ap.path_M) {
    const Eigen::Vector3d g(w.x(), w.y(), 0);
    const double d = (g - p).norm();
    if (d >= left) return p + (g - p) * (left / d);
    left -= d;
    p = g;
  }
  return p;
}

// The wall patch is seen first from 18 m (uncovered) and never again: scans near the viewpoints chosen for
// it leave it unresolved, and it is given up after target_attempts such scans, not before, and then
// exploration completes.
TEST(CompletionRule, AViewpointWhoseTargetStaysUnseenIsGivenUpAfterKScans) {
  SubmapPlanner planner(scene_config());
  Eigen::Vector3d pos(2, 10.5, 0);
  scan_from(planner, pos, true);
  const std::vector<AgentId> agents{1};
  PlanResult r = planner.plan(0.0, agents, PlanMode::kCooperative);
  ASSERT_EQ(r.agents[0].status, AgentStatus::kExploring);
  EXPECT_GT(r.agents[0].viewpoints, 0);
  EXPECT_FALSE(r.exploration_complete);
  int visits_when_given_up = -1;
  bool complete = false;
  for (int k = 1; k <= 80 && !complete; ++k) {
    pos = follow(r.agents[0], pos, 2.0);
    scan_from(planner, pos, false);
    r = planner.plan(k, agents, PlanMode::kCooperative);
    if (visits_when_given_up < 0 && r.targets_given_up_tried > 0) visits_when_given_up = r.visits_by_scan;
    complete = r.exploration_complete;
  }
  EXPECT_TRUE(complete);
  EXPECT_GE(r.targets_given_up_tried, 3) << "the patch's voxels";
  EXPECT_GE(visits_when_given_up, 2) << "given up before two scans from its viewpoints";
  EXPECT_EQ(r.cells_exploring, 0);
}

// The same scene, the agent drives to its viewpoints and no scan arrives (all keyframes lost, or standing:
// a standing robot sends none): the planner must not declare completion from the pose (before session 5
// what the agent's own pose "saw" was given up, so this completed); once a scan covering the patch
// arrives, it completes.
TEST(CompletionRule, CompletionWaitsForTheScanFromTheViewpoint) {
  SubmapPlanner planner(scene_config());
  Eigen::Vector3d pos(2, 10.5, 0);
  scan_from(planner, pos, true);
  const std::vector<AgentId> agents{1};
  PlanResult r = planner.plan(0.0, agents, PlanMode::kCooperative);
  ASSERT_FALSE(r.agents[0].path_M.empty());
  // Drive to the first viewpoint without any scan on the way (all keyframes lost), and stand there.
  for (int k = 1; k <= 20; ++k) {
    pos = follow(r.agents[0], pos, 2.0);
    planner.set_agent_position(1, pos + Eigen::Vector3d(0, 0, 0.72));
    r = planner.plan(k, agents, PlanMode::kCooperative);
    ASSERT_FALSE(r.exploration_complete) << "complete at " << k << " s without the scan from the viewpoint";
  }
  // The scan from where it stands covers the patch (if near enough; else the agent goes on): completion follows.
  bool complete = false;
  for (int k = 21; k <= 100 && !complete; ++k) {
    pos = follow(r.agents[0], pos, 2.0);
    scan_from(planner, pos, (Eigen::Vector3d(20, 10.5, 1.5) - sensor_at(pos.x(), pos.y()).translation()).norm() <= 12);
    r = planner.plan(k, agents, PlanMode::kCooperative);
    complete = r.exploration_complete;
  }
  EXPECT_TRUE(complete);
  EXPECT_EQ(r.targets_given_up_tried, 0) << "the patch was covered, nothing to give up";
}

// A floor strip that goes on beyond what was scanned (its far end is a frontier). The agent stands at the
// rim and sends no scan: the frontiers are not given up from its pose, and the cell holding them is not
// exhausted from inside (before session 5 it was, and exploration was declared complete).
TEST(CompletionRule, ACellWithALiveFrontierIsNotExhausted) {
  SubmapPlanner planner(scene_config());
  const Eigen::Isometry3d T = sensor_at(2, 2);
  std::vector<Eigen::Vector3f> pts;
  for (double x = 0.25; x < 9; x += 0.25)
    for (double y = 0.25; y < 4; y += 0.25)
      if ((Eigen::Vector3d(x, y, 0) - T.translation()).norm() > 0.8) pts.push_back((T.inverse() * Eigen::Vector3d(x, y, 0)).cast<float>());
  for (double x = 0; x < 9; x += 0.25)
    for (double z = 0.1; z <= 2.5; z += 0.25)
      for (double y : {0.0, 4.0}) pts.push_back((T.inverse() * Eigen::Vector3d(x, y, z)).cast<float>());
  planner.add_scan(1, T, pts);
  const Eigen::Vector3d rim(8, 2, 0.72);
  planner.set_agent_position(1, rim);
  const std::vector<AgentId> agents{1};
  for (int k = 0; k < 30; ++k) {
    const PlanResult r = planner.plan(k, agents, PlanMode::kCooperative);
    ASSERT_FALSE(r.exploration_complete) << "at " << k << " s";
    EXPECT_EQ(r.cells_exhausted_in_horizon, 0);
  }
  EXPECT_EQ(planner.cell_status({8.5, 2, 0.2}), SubmapPlanner::CellStatus::kExploring);
}

TEST(WorldModelFrontiers, AGivenUpFrontierLeavesItsCell) {
  ExploreConfig c = scene_config();
  WorldModel w(c);
  const Eigen::Isometry3d T = sensor_at(2, 2);
  std::vector<Eigen::Vector3f> pts;
  for (double x = 0.25; x < 6; x += 0.25)
    for (double y = 0.25; y < 6; y += 0.25) pts.push_back((T.inverse() * Eigen::Vector3d(x, y, 0)).cast<float>());
  w.add_scan(T, pts);
  w.update();
  int before = 0;
  for (const auto& [key, counts] : w.cells()) before += counts.frontiers;
  ASSERT_GT(before, 0);
  // Give up every frontier of the column (5.75, 2.75): the counts drop by as many as were live there.
  int given = 0;
  w.for_each_column([&](int ix, int iy, const WorldModel::Column& col) {
    for (const WorldModel::GroundLevel& g : col.ground) {
      if (!g.frontier || given >= 3) continue;
      const uint64_t key = w.frontier_key(ix, iy, g.z);
      EXPECT_TRUE(w.frontier_live(key));
      w.give_up_frontier(key);
      w.give_up_frontier(key);  // twice: counted once
      EXPECT_FALSE(w.frontier_live(key));
      ++given;
    }
  });
  int after = 0;
  for (const auto& [key, counts] : w.cells()) after += counts.frontiers;
  EXPECT_EQ(after, before - given);
  // A later update of those columns keeps them out of the count.
  w.add_scan(T, pts);
  w.update();
  int again = 0;
  for (const auto& [key, counts] : w.cells()) again += counts.frontiers;
  EXPECT_EQ(again, after);
}

}  // namespace
}  // namespace muitare::explore
