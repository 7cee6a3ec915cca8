// The incrementally maintained traversability graph and roadmap equal the ones built from scratch from the
// same world model, after every update: on a two-floor building scanned along a path, and on random
// clutter whose columns keep gaining and losing ground levels (freed and reused node ids, compaction).
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <tuple>

#include "server/explore/graph/incremental_nav_graph.hpp"
#include "synthetic_world.hpp"

namespace muitare::explore {
namespace {

using NodeKey = std::tuple<int, int, float>;  // column and height: what a node is, whatever its id

NodeKey key_of(const NavGraph& nav, int u) { return {nav.ix[u], nav.iy[u], nav.graph.pos[u].z()}; }

struct CanonicalGraph {
  std::vector<std::tuple<NodeKey, bool, bool, bool, bool>> nodes;  // node, frontier, near obstacle, steep, tight
  std::vector<std::tuple<NodeKey, NodeKey, float>> edges;
  bool operator==(const CanonicalGraph&) const = default;
};

CanonicalGraph canonical(const NavGraph& nav) {
  CanonicalGraph c;
  int live = 0;
  for (int u = 0; u < nav.graph.size(); ++u) {
    if (!nav.alive[u]) {
      for (int e = nav.graph.offsets[u]; e < nav.graph.offsets[u + 1]; ++e) EXPECT_LT(nav.graph.targets[e], 0);
      continue;
    }
    ++live;
    c.nodes.emplace_back(key_of(nav, u), nav.frontier[u] != 0, nav.near_obstacle[u] != 0, nav.steep[u] != 0, nav.tight[u] != 0);
    for (int e = nav.graph.offsets[u]; e < nav.graph.offsets[u + 1]; ++e) {
      const int v = nav.graph.targets[e];
      if (v < 0) continue;
      EXPECT_TRUE(nav.alive[v]);
      c.edges.emplace_back(key_of(nav, u), key_of(nav, v), nav.graph.costs[e]);
    }
  }
  EXPECT_EQ(live, nav.live_nodes());
  std::sort(c.nodes.begin(), c.nodes.end());
  std::sort(c.edges.begin(), c.edges.end());
  return c;
}

struct CanonicalRoadmap {
  std::vector<std::pair<NodeKey, NodeKey>> membership;  // fine node -> its patch's representative
  std::vector<std::tuple<NodeKey, NodeKey, float>> edges;
  bool operator==(const CanonicalRoadmap&) const = default;
};

CanonicalRoadmap canonical(const NavGraph& nav, const Roadmap& rm) {
  CanonicalRoadmap c;
  for (int u = 0; u < nav.graph.size(); ++u) {
    if (!nav.alive[u]) continue;
    const int p = rm.node_of_fine[u];
    EXPECT_GE(p, 0);
    if (p < 0) continue;
    EXPECT_EQ(rm.graph.pos[p], nav.graph.pos[rm.fine_rep[p]]);
    c.membership.emplace_back(key_of(nav, u), key_of(nav, rm.fine_rep[p]));
  }
  for (int p = 0; p < rm.graph.size(); ++p) {
    if (rm.fine_rep[p] < 0) {
      EXPECT_EQ(rm.graph.offsets[p], rm.graph.offsets[p + 1]);  // a freed roadmap node has no edges
      continue;
    }
    for (int e = rm.graph.offsets[p]; e < rm.graph.offsets[p + 1]; ++e) {
      const int q = rm.graph.targets[e];
      c.edges.emplace_back(key_of(nav, rm.fine_rep[p]), key_of(nav, rm.fine_rep[q]), rm.graph.costs[e]);
    }
  }
  std::sort(c.membership.begin(), c.membership.end());
  std::sort(c.edges.begin(), c.edges.end());
  return c;
}

int block_cells(const ExploreConfig& cfg) {
  return std::max(1, static_cast<int>(std::lround(cfg.roadmap_block_m / cfg.column_size_m)));
}

// After world.update(): the incremental graph and roadmap against the ones built from scratch.
void expect_same_as_scratch(WorldModel& world, IncrementalNavGraph& inc, bool with_roadmap = true) {
  world.update();
  inc.update(world);
  const NavGraph scratch = build_nav_graph(world);
  const Roadmap scratch_rm = build_roadmap(scratch, block_cells(world.config()));
  ASSERT_TRUE(canonical(inc.nav()) == canonical(scratch));
  if (with_roadmap) ASSERT_TRUE(canonical(inc.nav(), inc.roadmap()) == canonical(scratch, scratch_rm));
  else ASSERT_EQ(inc.roadmap().graph.size(), 0);
  // Renumbered, it is the scratch graph id for id (what SubmapPlanner plans on).
  const NavGraph same = canonical_nav_graph(inc.nav());
  ASSERT_EQ(same.graph.pos, scratch.graph.pos);
  ASSERT_EQ(same.graph.offsets, scratch.graph.offsets);
  ASSERT_EQ(same.graph.targets, scratch.graph.targets);
  ASSERT_EQ(same.graph.costs, scratch.graph.costs);
  ASSERT_EQ(same.ix, scratch.ix);
  ASSERT_EQ(same.iy, scratch.iy);
  ASSERT_EQ(same.frontier, scratch.frontier);
  ASSERT_EQ(same.near_obstacle, scratch.near_obstacle);
  ASSERT_EQ(same.steep, scratch.steep);
  ASSERT_EQ(same.tight, scratch.tight);
  ASSERT_EQ(same.alive, scratch.alive);
  ASSERT_EQ(same.live_nodes(), scratch.live_nodes());
  for (int u = 0; u < scratch.graph.size(); ++u) {
    const NavGraph::Levels* a = same.levels.find(scratch.ix[u], scratch.iy[u]);
    const NavGraph::Levels* b = scratch.levels.find(scratch.ix[u], scratch.iy[u]);
    ASSERT_TRUE(a != nullptr && b != nullptr);
    ASSERT_EQ(a->first, b->first);
    ASSERT_EQ(a->count, b->count);
  }
}

TEST(IncrementalNavGraph, EqualsScratchWhileScanningTwoFloors) {
  const test::SyntheticWorld building = test::SyntheticWorld::two_floors();
  ExploreConfig cfg;
  cfg.limit_surface_slope = true;
  cfg.robot_radius_m = 0.3;
  WorldModel world(cfg);
  IncrementalNavGraph inc(cfg);
  test::Lidar lidar;
  lidar.azimuth_step_deg = 1;
  int incremental = 0;
  for (double x = 3; x <= 27; x += 1.5) {
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(x, 6, 1), Eigen::Vector3d(x, 2, 1 + 3.5 * std::clamp((x - 4) / 20, 0.0, 1.0)),
                                     Eigen::Vector3d(x, 14, 4.5)}) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation() = p;
      world.add_scan(T, building.scan(T, lidar, 12, nullptr));
      expect_same_as_scratch(world, inc);
      if (HasFatalFailure()) return;
      if (!inc.last_update().full_rebuild && inc.last_update().changed_columns > 0) {
        ++incremental;
        EXPECT_LT(inc.last_update().edge_columns, static_cast<int>(world.column_count()) * 20);
      }
    }
  }
  EXPECT_GT(incremental, 20);  // most updates were incremental, not rebuilds
  // The ramp joins the floors in the incremental roadmap too.
  const NavGraph& nav = inc.nav();
  const int down = nav.find_node({10, 6, 1}, 2.5, 0.5, 2), up = nav.find_node({10, 14, 4.5}, 2.5, 0.5, 2);
  ASSERT_GE(down, 0);
  ASSERT_GE(up, 0);
  EXPECT_FALSE(astar(nav.graph, down, up).empty());
  DijkstraSearch d;
  d.run_all(inc.roadmap().graph, inc.roadmap().node_of_fine[down]);
  EXPECT_LT(d.dist(inc.roadmap().node_of_fine[up]), kInfCost);
}

// Without its roadmap (SubmapPlanner builds the roadmap from the renumbered graph) the graph is the same.
TEST(IncrementalNavGraph, WithoutRoadmapTheGraphStillEqualsScratch) {
  const test::SyntheticWorld building = test::SyntheticWorld::two_floors();
  ExploreConfig cfg;
  WorldModel world(cfg);
  IncrementalNavGraph inc(cfg, /*keep_roadmap=*/false);
  test::Lidar lidar;
  lidar.azimuth_step_deg = 2;
  for (double x = 3; x <= 27; x += 3) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(x, 6, 1);
    world.add_scan(T, building.scan(T, lidar, 12, nullptr));
    expect_same_as_scratch(world, inc, /*with_roadmap=*/false);
    if (HasFatalFailure()) return;
  }
}

// Random clutter: columns gain and lose ground levels all the time (a point just above a floor takes its
// clearance away), so node ids are freed, reused and, past the threshold, renumbered by a compaction.
TEST(IncrementalNavGraph, EqualsScratchUnderRandomClutter) {
  ExploreConfig cfg;
  cfg.footprint_fill_radius_m = 2;
  cfg.limit_surface_slope = true;
  cfg.robot_radius_m = 0.3;
  WorldModel world(cfg);
  IncrementalNavGraph inc(cfg);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> xy(-20, 20), unit(0, 1);
  // A floor first, then batches of clutter and hostile points.
  std::vector<Eigen::Vector3f> floor;
  for (float x = -20; x < 20; x += 0.25f)
    for (float y = -20; y < 20; y += 0.25f) floor.emplace_back(x, y, -1.0f + 0.02f * unit(rng));
  world.add_scan(Eigen::Isometry3d::Identity(), floor);
  expect_same_as_scratch(world, inc);
  int freed_reused = 0, rebuilds = 0;
  for (int batch = 0; batch < 40; ++batch) {
    std::vector<Eigen::Vector3f> pts;
    const Eigen::Vector2f centre(xy(rng) * 0.7f, xy(rng) * 0.7f);
    for (int i = 0; i < 400; ++i) {
      const float z = -1.0f + 4.0f * unit(rng);
      pts.emplace_back(centre.x() + 8 * (unit(rng) - 0.5f), centre.y() + 8 * (unit(rng) - 0.5f), z);
    }
    pts.emplace_back(std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f);
    pts.emplace_back(1e30f, 0.f, 0.f);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(centre.x(), centre.y(), 0.0);
    for (Eigen::Vector3f& p : pts) p -= T.translation().cast<float>();  // points in S
    world.add_scan(T, pts);
    const int before = inc.nav().graph.size();
    expect_same_as_scratch(world, inc);
    if (HasFatalFailure()) return;
    if (inc.last_update().full_rebuild) ++rebuilds;
    if (!inc.last_update().full_rebuild && inc.nav().graph.size() == before) ++freed_reused;
  }
  EXPECT_GT(freed_reused, 0);
  EXPECT_LT(rebuilds, 20);
}

}  // namespace
}  // namespace muitare::explore
