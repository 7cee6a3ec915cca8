// World model: coverage state, cell status transitions, multi-level ground, hostile points.
#include "server/explore/world/world_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "server/explore/global/global_planner.hpp"
#include "server/explore/graph/nav_graph.hpp"
#include "synthetic_world.hpp"

namespace muitare::explore {
namespace {

Eigen::Isometry3d at(double x, double y, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

// Points of a wall x = wx, y in [-4, 4], z in [0, 3], expressed in a sensor frame placed at T_M_S.
std::vector<Eigen::Vector3f> wall_points(double wx, const Eigen::Isometry3d& T_M_S) {
  std::vector<Eigen::Vector3f> pts;
  for (double y = -4; y <= 4; y += 0.25)
    for (double z = 0.1; z <= 3; z += 0.25) pts.push_back((T_M_S.inverse() * Eigen::Vector3d(wx, y, z)).cast<float>());
  return pts;
}

ExploreConfig no_fill() {
  ExploreConfig c;
  c.footprint_fill_radius_m = 0;  // no assumed ground: the cells hold only the wall
  return c;
}

CellState state_at(const WorldModel& w, const Eigen::Vector3d& p) {
  auto it = w.cells().find(w.cell_key(p));
  return it == w.cells().end() ? CellState::kUnexplored : cell_state(it->second, w.config());
}

TEST(WorldModel, CellGoesUnexploredExploringExplored) {
  WorldModel w(no_fill());
  const Eigen::Vector3d wall_cell(25, 0, 1);
  EXPECT_EQ(state_at(w, wall_cell), CellState::kUnexplored);
  // Seen from 25 m: beyond the 12 m coverage range, so uncovered surface: exploring.
  const Eigen::Isometry3d far = at(0, 0, 1);
  w.add_scan(far, wall_points(25, far));
  w.update();
  EXPECT_EQ(state_at(w, wall_cell), CellState::kExploring);
  EXPECT_EQ(w.covered_voxels(), 0u);
  // Seen from 5 m: covered, explored.
  const Eigen::Isometry3d near = at(20, 0, 1);
  w.add_scan(near, wall_points(25, near));
  w.update();
  EXPECT_EQ(state_at(w, wall_cell), CellState::kExplored);
  EXPECT_EQ(w.covered_voxels(), w.voxels().size());
}

TEST(WorldModel, ExhaustedCellIsExplored) {
  WorldModel w(no_fill());
  const Eigen::Isometry3d far = at(0, 0, 1);
  w.add_scan(far, wall_points(25, far));
  w.update();
  ASSERT_EQ(state_at(w, {25, 0, 1}), CellState::kExploring);
  w.mark_exhausted(w.cell_key({25, 0, 1}));
  EXPECT_EQ(state_at(w, {25, 0, 1}), CellState::kExplored);
}

TEST(WorldModel, GivenUpSurfaceNoLongerCountsAsUncovered) {
  WorldModel w(no_fill());
  const Eigen::Isometry3d far = at(0, 0, 1);
  w.add_scan(far, wall_points(25, far));
  w.update();
  for (uint32_t i = 0; i < w.voxels().size(); ++i) w.give_up_voxel(i);
  EXPECT_EQ(state_at(w, {25, 0, 1}), CellState::kExplored);
  EXPECT_EQ(w.cells().at(w.cell_key({25, 0, 1})).uncovered, 0);
}

TEST(WorldModel, FrontiersMakeACellExploring) {
  ExploreConfig c;  // with the assumed ground under the sensor: a disc of ground whose rim borders the unknown
  WorldModel w(c);
  w.add_scan(at(5, 5, 1), {});
  w.update();
  const auto& counts = w.cells().at(w.cell_key({5, 5, 0}));
  EXPECT_GE(counts.frontiers, c.cell_min_frontiers);
  EXPECT_EQ(state_at(w, {5, 5, 0}), CellState::kExploring);
}

TEST(WorldModel, TwoGroundLevelsUnderADeckAndNoneUnderALowObstacle) {
  test::SyntheticWorld world;
  test::Box floor, deck, table;
  floor.center = {0, 0, -0.15};
  floor.half = {30, 30, 0.15};
  deck.center = {8, 0, 3.35};
  deck.half = {4, 10, 0.15};  // top at 3.5, bottom at 3.2 (headroom 3.2 m)
  table.center = {-6, 0, 0.75};
  table.half = {1, 1, 0.05};  // a table top at 0.8 m: below it no clearance
  world.boxes = {floor, deck, table};
  const ExploreConfig cfg;
  WorldModel w(cfg);
  // The column holding a point (columns are cfg.column_size_m wide).
  auto column_at = [&](double x, double y) {
    return w.column(static_cast<int>(std::floor(x / cfg.column_size_m)), static_cast<int>(std::floor(y / cfg.column_size_m)));
  };
  test::Lidar lidar;
  // Scan from the floor and from the deck.
  std::vector<Eigen::Vector3d> sensors{{-9, 2, 1}};
  for (double x = 5; x <= 11; x += 3)
    for (double y = -8; y <= 8; y += 4) sensors.emplace_back(x, y, 4.5);  // on the deck
  for (double x = -3; x <= 9; x += 1.5)
    for (double y = -3; y <= 6; y += 1.5) sensors.emplace_back(x, y, 1);
  for (const Eigen::Vector3d& p : sensors) {
    const Eigen::Isometry3d T = at(p.x(), p.y(), p.z());
    w.add_scan(T, world.scan(T, lidar, 12, nullptr));
  }
  w.update();
  const WorldModel::Column* under_deck = column_at(5.5, 6.5);
  ASSERT_NE(under_deck, nullptr);
  ASSERT_EQ(under_deck->ground.size(), 2u);
  EXPECT_NEAR(under_deck->ground[0].z, 0.0, 0.05);
  EXPECT_NEAR(under_deck->ground[1].z, 3.5, 0.05);
  const WorldModel::Column* under_table = column_at(-5.5, 0.5);
  ASSERT_NE(under_table, nullptr);
  for (const auto& g : under_table->ground) EXPECT_GT(g.z, 0.5f) << "ground under a 0.8 m table top";
}

TEST(WorldModel, DropsHostilePoints) {
  WorldModel w(ExploreConfig{});
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const std::vector<Eigen::Vector3f> pts{{nan, 0, 0}, {inf, 1, 1}, {1e9f, 0, 0}, {0.1f, 0, 0}, {5, 0, 0}};
  EXPECT_EQ(w.add_scan(at(0, 0, 1), pts), 4u);
  Eigen::Isometry3d bad = at(0, 0, 1);
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(w.add_scan(bad, pts), pts.size());
  Eigen::Isometry3d huge = at(2e9, 0, 1);
  const std::vector<Eigen::Vector3f> one{{5, 0, 0}};
  EXPECT_EQ(w.add_scan(huge, one), 1u);
  w.update();
  EXPECT_EQ(w.voxels().size(), 1u);
}

// The loop's corridors were cut by points seen from 13-21 m (a keyframe's yaw error moves them sideways by
// range x error, so a far wall or pillar lands on floor the robot drove over): with kTargetVisits such
// far points do not close the free space above ground seen from near, while a column seen only from afar
// keeps its points and points seen from near still block.
std::vector<float> ground_levels(const WorldModel& w, double x, double y) {
  std::vector<float> out;
  const double res = w.config().column_size_m;
  if (const WorldModel::Column* c = w.column(static_cast<int>(std::floor(x / res)), static_cast<int>(std::floor(y / res))))
    for (const WorldModel::GroundLevel& g : c->ground) out.push_back(g.z);
  return out;
}

std::vector<Eigen::Vector3f> floor_patch(double x0, double x1, const Eigen::Isometry3d& T_M_S) {
  std::vector<Eigen::Vector3f> pts;
  for (double x = x0; x <= x1; x += 0.1)
    for (double y = -1; y <= 1; y += 0.1) pts.push_back((T_M_S.inverse() * Eigen::Vector3d(x, y, 0)).cast<float>());
  return pts;
}

std::vector<Eigen::Vector3f> post(double x, double y, const Eigen::Isometry3d& T_M_S) {
  std::vector<Eigen::Vector3f> pts;
  for (double z = 0.3; z <= 2.0; z += 0.1) pts.push_back((T_M_S.inverse() * Eigen::Vector3d(x, y, z)).cast<float>());
  return pts;
}

TEST(WorldModel, FarPointsDoNotCloseTheFreeSpaceAboveGroundSeenFromNear) {
  ExploreConfig cfg = no_fill();
  cfg.completion_rule = CompletionRule::kTargetVisits;
  ASSERT_GT(cfg.obstacle_range_m, 8);
  ASSERT_LT(cfg.obstacle_range_m, 20);
  WorldModel w(cfg);
  const Eigen::Isometry3d here = at(0, 0, 1), afar = at(-20, 0, 1), beside = at(3, 0, 1);
  w.add_scan(here, floor_patch(4, 6, here));   // floor 4-6 m away: ground
  w.add_scan(afar, post(5.05, 0.05, afar));    // a post 25 m away from the second scan, over that floor
  w.add_scan(afar, post(12.05, 0.05, afar));   // ... and one 32 m off where nothing else was seen: kept
  w.update();
  // (Its part above the clearance band stays: an unreachable level on top.)
  ASSERT_FALSE(ground_levels(w, 5.05, 0.05).empty());
  EXPECT_NEAR(ground_levels(w, 5.05, 0.05)[0], 0.0, 0.05) << "the far post closed the floor";
  ASSERT_EQ(ground_levels(w, 12.05, 0.05).size(), 1u);
  EXPECT_GT(ground_levels(w, 12.05, 0.05)[0], 1.5f) << "a column seen only from afar lost its points";
  // Seen from 2 m, the post is there: the floor under it is no longer ground.
  w.add_scan(beside, post(5.05, 0.05, beside));
  w.update();
  for (float z : ground_levels(w, 5.05, 0.05)) EXPECT_GT(z, 1.5f);
  // The session-4 rule keeps every point an obstacle (measured worse with the far rule, docs/explore.md).
  ExploreConfig cells = no_fill();
  cells.completion_rule = CompletionRule::kCellExhaustion;
  WorldModel w4(cells);
  w4.add_scan(here, floor_patch(4, 6, here));
  w4.add_scan(afar, post(5.05, 0.05, afar));
  w4.update();
  for (float z : ground_levels(w4, 5.05, 0.05)) EXPECT_GT(z, 1.5f);
}

// A point in the clearance band that later scans hitting the floor under it do not hit again was misplaced
// (a wall smeared by a drifted keyframe pose into a door): after stale_obstacle_scans such scans it no
// longer closes the floor. A real obstacle, hit again by every scan that hits the floor around it, stays.
TEST(WorldModel, AnObstacleThatLaterScansSeeThroughStopsClosingTheFloor) {
  ExploreConfig cfg = no_fill();
  cfg.stale_obstacle_scans = 3;  // off by default (explore_config.hpp)
  const int k = cfg.stale_obstacle_scans;
  WorldModel w(cfg);
  const Eigen::Isometry3d here = at(0, 0, 1);
  auto with = [&](std::vector<Eigen::Vector3f> a, const std::vector<Eigen::Vector3f>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
  };
  const std::vector<Eigen::Vector3f> real = post(4.55, -0.55, here);
  w.add_scan(here, with(with(floor_patch(4, 6, here), post(5.05, 0.05, here)), real));  // floor, misplaced post, real post
  w.update();
  for (float z : ground_levels(w, 5.05, 0.05)) EXPECT_GT(z, 1.5f) << "the post closes the floor at first";
  for (int i = 1; i < k; ++i) {
    w.add_scan(here, with(floor_patch(4, 6, here), real));  // the floor again, not the misplaced post
    w.update();
  }
  for (float z : ground_levels(w, 5.05, 0.05)) EXPECT_GT(z, 1.5f) << "open before " << k << " scans";
  w.add_scan(here, with(floor_patch(4, 6, here), real));
  w.update();
  ASSERT_FALSE(ground_levels(w, 5.05, 0.05).empty());
  EXPECT_NEAR(ground_levels(w, 5.05, 0.05)[0], 0.0, 0.05) << "the misplaced post still closes the floor";
  for (float z : ground_levels(w, 4.55, -0.55)) EXPECT_GT(z, 1.5f) << "the real post no longer closes the floor";
  // Hit again, it closes the floor again.
  w.add_scan(here, with(floor_patch(4, 6, here), post(5.05, 0.05, here)));
  w.update();
  for (float z : ground_levels(w, 5.05, 0.05)) EXPECT_GT(z, 1.5f);
  // Off (0): every point stays an obstacle.
  ExploreConfig off = no_fill();
  off.stale_obstacle_scans = 0;
  WorldModel w0(off);
  w0.add_scan(here, with(floor_patch(4, 6, here), post(5.05, 0.05, here)));
  for (int i = 0; i < 2 * k; ++i) w0.add_scan(here, floor_patch(4, 6, here));
  w0.update();
  for (float z : ground_levels(w0, 5.05, 0.05)) EXPECT_GT(z, 1.5f);
}

// Ground raised above the floor that no agent reaches (a roof seen from below the rim, a canopy) has
// frontiers all round that no scan from the floor can resolve (the map records hits, and beyond the rim is
// air): its cell is not routed. Floor-level ground that is merely not joined (beyond a gap) stays routed.
TEST(GlobalPlannerCells, RaisedUnreachableFrontiersAreNotRoutedFloorLevelOnesAre) {
  ExploreConfig cfg;
  WorldModel w(cfg);
  const Eigen::Isometry3d S = at(17, 5, cfg.sensor_height_m);
  std::vector<Eigen::Vector3f> pts;
  auto add = [&](double x, double y, double z) { pts.push_back((S.inverse() * Eigen::Vector3d(x, y, z)).cast<float>()); };
  for (double x = 0.1; x < 20; x += 0.25)  // the agents' floor, 20 x 20 m, walled all round (no frontier)
    for (double y = 0.1; y < 20; y += 0.25) add(x, y, 0);
  for (double t = 0.1; t < 20; t += 0.25)
    for (double z = 0.1; z < 2.6; z += 0.2) add(t, 0.05, z), add(t, 19.95, z), add(0.05, t, z), add(19.95, t, z);
  for (double x = 23.1; x < 28; x += 0.25)  // a roof 4 m up beyond the wall, within coverage range
    for (double y = 2.1; y < 8; y += 0.25) add(x, y, 4.0);
  for (double x = 23.1; x < 28; x += 0.25)  // floor-level ground beyond the wall, not joined
    for (double y = 12.1; y < 18; y += 0.25) add(x, y, 0.0);
  w.add_scan(S, pts);
  w.update();
  const uint64_t roof = w.cell_key({25, 5, 4}), floor_beyond = w.cell_key({25, 15, 0});
  ASSERT_TRUE(w.cells().count(roof));
  ASSERT_TRUE(w.cells().count(floor_beyond));
  ASSERT_EQ(cell_state(w.cells().at(roof), cfg), CellState::kExploring);
  ASSERT_GE(w.cells().at(roof).frontiers, cfg.cell_min_frontiers);
  ASSERT_LT(w.cells().at(roof).uncovered, cfg.cell_min_uncovered);
  ASSERT_EQ(cell_state(w.cells().at(floor_beyond), cfg), CellState::kExploring);
  const NavGraph nav = build_nav_graph(w);
  const Roadmap rm = build_roadmap(nav, 12);
  GlobalPlanRequest req;
  req.agent_nodes = {nav.find_node({10, 10, 1}, 2.5, 0.5, 2)};
  ASSERT_GE(req.agent_nodes[0], 0);
  GlobalPlanner gp(cfg);
  const GlobalPlan plan = gp.plan(w, nav, rm, req);
  const std::vector<uint64_t>& routed = plan.cells[0];
  EXPECT_EQ(std::count(routed.begin(), routed.end(), roof), 0) << "routed to a roof nobody can stand on";
  EXPECT_GE(plan.beyond_reach_cells, 1);
  EXPECT_EQ(std::count(routed.begin(), routed.end(), floor_beyond), 1) << "floor beyond a gap must stay routed";
  EXPECT_TRUE(std::binary_search(plan.unassigned_cells.begin(), plan.unassigned_cells.end(), roof));
}

}  // namespace
}  // namespace muitare::explore
