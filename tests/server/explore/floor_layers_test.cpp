// Cell z layers aligned to floors: the layer table (FloorLayers), floors found by the world model in scans of
// two stacked floors, and the planner end to end: an upper floor seen only from below stays to be explored
// until an agent has been up there.
#include "server/explore/world/floor_layers.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "server/explore/submap_planner.hpp"
#include "server/explore/world/world_model.hpp"
#include "synthetic_world.hpp"

namespace muitare::explore {
namespace {

TEST(FloorLayers, WithoutFloorsTheLayersAreThePlainGrid) {
  const FloorLayers l(5.0, 0.5, 2.0);
  EXPECT_EQ(l.layer(0.0), 0);
  EXPECT_EQ(l.layer(4.99), 0);
  EXPECT_EQ(l.layer(5.0), 1);
  EXPECT_EQ(l.layer(-0.01), -1);
  EXPECT_DOUBLE_EQ(l.layer_min(1), 5.0);
  EXPECT_DOUBLE_EQ(l.layer_max(-1), 0.0);
}

TEST(FloorLayers, EveryFloorStartsALayerUnderItsGround) {
  FloorLayers l(5.0, 0.5, 2.0);
  EXPECT_TRUE(l.add_floor(0.0));
  EXPECT_TRUE(l.add_floor(6.4));
  EXPECT_TRUE(l.add_floor(3.2));
  EXPECT_FALSE(l.add_floor(3.0)) << "within the separation of 3.2";
  EXPECT_FALSE(l.add_floor(std::numeric_limits<double>::quiet_NaN()));
  ASSERT_EQ(l.floors().size(), 3u);
  // Storeys of 3.2 m: one layer each, from 0.5 m under the floor.
  EXPECT_EQ(l.layer(0.0), 0);
  EXPECT_EQ(l.layer(2.69), 0);
  EXPECT_EQ(l.layer(2.9), 1) << "the slab under floor 1 (the ceiling seen from below) is floor 1's";
  EXPECT_EQ(l.layer(3.2), 1);
  EXPECT_EQ(l.layer(6.4), 2);
  EXPECT_NEAR(l.layer_min(1), 2.7, 1e-9);
  EXPECT_NEAR(l.layer_max(1), 5.9, 1e-9);
  // Above the top floor and below the first: plain 5 m layers.
  EXPECT_EQ(l.layer(5.9 + 4.99), 2);
  EXPECT_EQ(l.layer(5.9 + 5.01), 3);
  EXPECT_NEAR(l.layer_min(3), 10.9, 1e-9);
  EXPECT_EQ(l.layer(-0.6), -1);
  EXPECT_NEAR(l.layer_min(-1), -5.5, 1e-9);
  // layer() and layer_min() agree everywhere.
  for (double z = -12; z < 20; z += 0.05) {
    const int k = l.layer(z);
    EXPECT_LE(l.layer_min(k), z + 1e-9) << z;
    EXPECT_GT(l.layer_max(k), z - 1e-9) << z;
  }
}

TEST(FloorLayers, ATallStoreyIsSplit) {
  FloorLayers l(5.0, 0.5, 2.0);
  l.add_floor(0.0);
  l.add_floor(12.0);  // 12 m apart: three 4 m layers between the bases
  EXPECT_EQ(l.layer(3.4), 0);
  EXPECT_EQ(l.layer(3.6), 1);
  EXPECT_EQ(l.layer(11.4), 2);
  EXPECT_EQ(l.layer(11.6), 3);
  EXPECT_NEAR(l.layer_min(2), 7.5, 1e-9);
}

// Scans of the synthetic two-floor building (floors at 0 and 3.5, a ramp between them) from the lower floor.
constexpr double kSensorHeight = 1.0;
Eigen::Isometry3d sensor_at(double x, double y, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z + kSensorHeight);
  return T;
}

TEST(WorldModelFloors, TwoStackedFloorsAreFoundAndKeptInSeparateCells) {
  const test::SyntheticWorld w = test::SyntheticWorld::two_floors();
  ExploreConfig cfg;
  WorldModel model(cfg);
  for (double x = 3; x <= 27; x += 3) {
    const Eigen::Isometry3d T = sensor_at(x, 12, 0);
    model.add_scan(T, w.scan(T, test::Lidar{}, cfg.coverage_range_m, nullptr));
    model.update();
  }
  ASSERT_EQ(model.floors().size(), 2u);
  EXPECT_NEAR(model.floors()[0], 0.0, 0.2);
  EXPECT_NEAR(model.floors()[1], 3.5, 0.4) << "the deck's underside (3.2) or its top (3.5)";
  const uint64_t lower = model.cell_key({15, 15, 0.5}), upper = model.cell_key({15, 15, 4.0});
  EXPECT_NE(lower, upper);
  EXPECT_TRUE(model.cell_at_ground_level(lower, 0.0));
  EXPECT_FALSE(model.cell_at_ground_level(upper, 0.0));
  EXPECT_TRUE(model.cell_at_ground_level(upper, 3.5));
  const WorldModel::CellBox b = model.cell_bounds(unpack_key(upper));
  EXPECT_LE(b.min.z(), 3.2);
  EXPECT_GT(b.max.z(), 5.0);
  // Counts survive the re-keying: every voxel in exactly one cell; counted (surface, uncovered) when seen
  // from its cell's floor.
  int surface = 0, uncovered = 0;
  for (const auto& [key, c] : model.cells()) {
    surface += c.surface;
    uncovered += c.uncovered;
    int in_cell = 0;
    if (const std::vector<uint32_t>* ids = model.cell_voxels(key))
      for (uint32_t id : *ids) {
        EXPECT_EQ(model.voxels()[id].cell, key);
        in_cell += model.voxels()[id].from_level;
      }
    EXPECT_EQ(in_cell, c.surface);
  }
  int from_level = 0, unresolved = 0;
  for (const auto& v : model.voxels()) {
    from_level += v.from_level;
    unresolved += v.from_level && !v.resolved();
  }
  EXPECT_EQ(surface, from_level);
  EXPECT_EQ(uncovered, unresolved);
  // The deck's underside, seen from below only, does not count for the upper floor's cell.
  const auto it = model.cells().find(upper);
  EXPECT_TRUE(it == model.cells().end() || it->second.surface == 0);
}

TEST(WorldModelFloors, OneLevelKeepsThePlainGrid) {
  const test::SyntheticWorld w = test::SyntheticWorld::rooms(40, 30, 3, 2);
  ExploreConfig cfg;
  WorldModel model(cfg);
  for (double x = 3; x <= 36; x += 3) {
    const Eigen::Isometry3d T = sensor_at(x, 5, 0);
    model.add_scan(T, w.scan(T, test::Lidar{}, cfg.coverage_range_m, nullptr));
    model.update();
  }
  EXPECT_TRUE(model.floors().empty());
  EXPECT_EQ(model.cell_rekeys(), 0);
  EXPECT_EQ(unpack_key(model.cell_key({5, 5, 0.0})).z, 0);
  EXPECT_EQ(unpack_key(model.cell_key({5, 5, 5.0})).z, 1);
  for (const auto& v : model.voxels()) EXPECT_TRUE(v.from_level);
}

// The planner on the lower floor only: its scans see the upper deck's underside, the walls above it only
// from afar, the ramp's foot. Whatever it does down there, the upper floor's cells are not explored.
TEST(FloorsInThePlanner, AnUpperFloorIsExploredOnlyWhenVisited) {
  const test::SyntheticWorld w = test::SyntheticWorld::two_floors();
  ExploreConfig cfg;
  cfg.global_max_iterations = 50;
  cfg.global_time_limit_ms = 60000;
  SubmapPlanner planner(cfg);
  const AgentId a = 1;
  const std::vector<AgentId> ids{a};
  const Eigen::Vector3d upper_cell_point(15, 15, 4.5);  // over the deck, between its walls
  double t = 0;
  for (int round = 0; round < 3; ++round) {
    for (double x = 2; x <= 28; x += 2) {
      for (double y : {6.0, 10.0, 14.0, 18.0}) {
        const Eigen::Isometry3d T = sensor_at(x, y, 0);
        planner.add_scan(a, T, w.scan(T, test::Lidar{}, cfg.coverage_range_m, nullptr));
        planner.set_agent_position(a, T.translation());
        planner.plan(t += 1, ids, PlanMode::kCooperative);
      }
    }
  }
  EXPECT_NE(planner.cell_status(upper_cell_point), SubmapPlanner::CellStatus::kExplored);
  // Up on the deck, the same cell gets covered and explored.
  for (int round = 0; round < 2; ++round) {
    for (double x = 2; x <= 28; x += 2) {
      for (double y : {10.0, 14.0, 18.0}) {
        const Eigen::Isometry3d T = sensor_at(x, y, 3.5);
        planner.add_scan(a, T, w.scan(T, test::Lidar{}, cfg.coverage_range_m, nullptr));
        planner.set_agent_position(a, T.translation());
        planner.plan(t += 1, ids, PlanMode::kCooperative);
      }
    }
  }
  EXPECT_EQ(planner.cell_status(upper_cell_point), SubmapPlanner::CellStatus::kExplored);
}

}  // namespace
}  // namespace muitare::explore
