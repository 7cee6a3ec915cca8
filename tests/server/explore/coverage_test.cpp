// Coverage with occlusion: the line-of-sight grid, what the local planner counts as coverable behind a
// wall, and the local planner covering a constructed room.
#include <gtest/gtest.h>

#include <random>
#include <unordered_set>

#include "server/explore/graph/nav_graph.hpp"
#include "server/explore/local/local_planner.hpp"
#include "server/explore/local/occlusion_grid.hpp"
#include "server/explore/local/region_graph.hpp"
#include "synthetic_world.hpp"

namespace muitare::explore {
namespace {

Eigen::Isometry3d at(const Eigen::Vector3d& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = p;
  return T;
}

TEST(OcclusionGrid, WallsBlockGroundDoesNot) {
  OcclusionGrid g({-10, -10, -1}, {10, 10, 4}, 1.0f);
  // A wall voxel column at x = 3 (points from 0 to 3 m high).
  for (float z = 0.5f; z < 3; z += 1) g.add_obstacle({3.5f, 0.5f, z}, z - 0.5f, z + 0.45f);
  const Eigen::Vector3f eye(0.5f, 0.5f, 1.0f);
  EXPECT_FALSE(g.line_of_sight(eye, {7.5f, 0.5f, 1.0f}, 0.5f, 1.0f));
  EXPECT_TRUE(g.line_of_sight(eye, {7.5f, 4.5f, 1.0f}, 0.5f, 1.0f));   // beside the wall
  EXPECT_TRUE(g.line_of_sight(eye, {3.5f, 0.5f, 1.0f}, 0.5f, 1.0f));   // the wall itself (its own voxel skipped)
  EXPECT_TRUE(g.line_of_sight(eye, eye, 0.5f, 1.0f));
  EXPECT_FALSE(g.blocked_at({-50, 0, 0}));  // outside the grid: free
}

// Uncovered surface behind a wall without a door is not coverable from the agent's side; without the wall it is.
TEST(LocalCoverage, OcclusionDecidesWhatIsCoverable) {
  double coverable[2] = {0, 0};  // share of the hidden surface's voxels that are coverable
  for (int with_wall = 0; with_wall < 2; ++with_wall) {
    test::SyntheticWorld world = test::SyntheticWorld::rooms(15, 15, 1, 1);
    if (with_wall) {
      test::Box wall;
      wall.center = {15, 7.5, 1.5};
      wall.half = {0.1, 7.5, 1.5};
      world.boxes.push_back(wall);
    } else {
      world.boxes.erase(world.boxes.begin() + 4);  // the room's x = 15 wall: open towards +x
    }
    ExploreConfig cfg;
    cfg.local_path_margin_m = 0;
    WorldModel w(cfg);
    test::Lidar lidar;
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(7, 7, 1), Eigen::Vector3d(4, 11, 1), Eigen::Vector3d(11, 4, 1)}) {
      w.add_scan(at(p), world.scan(at(p), lidar, cfg.coverage_range_m, nullptr));
    }
    // Uncovered surface at x = 21, seen "from" 17 m away.
    std::vector<Eigen::Vector3f> far;
    const Eigen::Isometry3d T = at({4, 7, 1});
    for (double y = 3; y <= 12; y += 0.5)
      for (double z = 0.2; z <= 2.2; z += 0.5) far.push_back((T.inverse() * Eigen::Vector3d(21, y, z)).cast<float>());
    const uint32_t before = static_cast<uint32_t>(w.voxels().size());
    w.add_scan(T, far);
    const uint32_t added = static_cast<uint32_t>(w.voxels().size()) - before;
    ASSERT_GT(added, 20u);
    w.update();
    const NavGraph nav = build_nav_graph(w);
    LocalPlanner lp(cfg);
    LocalPlanRequest req;
    req.agent_node = nav.find_node({7, 7, 1}, 2.5, 0.5, 2);
    ASSERT_GE(req.agent_node, 0);
    const LocalPlan plan = lp.plan(w, nav, req);
    int n = 0;
    for (uint32_t id : plan.coverable_voxels) n += id >= before && id < before + added;
    coverable[with_wall] = static_cast<double>(n) / added;
    if (!with_wall) {
      EXPECT_GT(plan.viewpoints, 0);
    }
  }
  EXPECT_GT(coverable[0], 0.8) << "open: the surface is in view";
  EXPECT_EQ(coverable[1], 0.0) << "the wall must hide the surface behind it";
}

// The local planner's paths, driven and scanned along, cover a room that fits its horizon.
TEST(LocalPlanner, CoversAConstructedRoom) {
  test::SyntheticWorld world = test::SyntheticWorld::rooms(28, 26, 1, 1);
  // Two more pillars to hide parts of the walls from the centre.
  for (const Eigen::Vector3d& c : {Eigen::Vector3d(20, 8, 1.5), Eigen::Vector3d(8, 19, 1.5)}) {
    test::Box b;
    b.center = c;
    b.half = {1.0, 1.0, 1.5};
    world.boxes.push_back(b);
  }
  ExploreConfig cfg;
  WorldModel w(cfg);
  test::Lidar lidar;
  std::unordered_set<uint64_t> observed;
  const std::vector<uint64_t> samples = world.surface_samples(0.5, 0.25, 2.75);
  auto scan_at = [&](const Eigen::Vector3d& ground) {
    const Eigen::Isometry3d T = at(ground + Eigen::Vector3d(0, 0, cfg.sensor_height_m));
    w.add_scan(T, world.scan(T, lidar, cfg.coverage_range_m, &observed));
  };
  auto coverage = [&] {
    size_t n = 0;
    for (uint64_t s : samples) n += observed.count(s);
    return static_cast<double>(n) / samples.size();
  };
  Eigen::Vector3d agent(14, 13, 0);
  scan_at(agent);
  const double initial = coverage();
  int rounds = 0;
  for (; rounds < 8; ++rounds) {
    w.update();
    const NavGraph nav = build_nav_graph(w);
    LocalPlanner lp(cfg);
    LocalPlanRequest req;
    req.agent_node = nav.find_node(agent + Eigen::Vector3d(0, 0, 1), 2.5, 0.5, 2);
    ASSERT_GE(req.agent_node, 0);
    req.seed = 11 + rounds;
    const LocalPlan plan = lp.plan(w, nav, req);
    if (plan.viewpoints == 0) break;
    for (int v : plan.path_nodes) {
      const Eigen::Vector3d p = nav.graph.pos[v].cast<double>();
      EXPECT_TRUE(world.interior.contains(p.head<2>()));
      EXPECT_EQ(world.raycast(agent + Eigen::Vector3d(0, 0, 0.5), (p - agent).normalized(), (p - agent).norm()) <
                    (p - agent).norm() - 1e-6,
                false)
          << "path goes through an obstacle";
      agent = p;
      scan_at(agent);
    }
  }
  std::printf("room coverage %.3f -> %.3f in %d rounds\n", initial, coverage(), rounds);
  EXPECT_LT(initial, 0.8);
  // Coverage is planned per 1 m voxel and measured per 0.5 m sample: a voxel counts as covered once any of
  // its points was seen from within range, so a few samples of covered voxels stay unseen.
  EXPECT_GE(coverage(), 0.90);
  EXPECT_LT(rounds, 8);
}

// The local planner searches between its viewpoints on a compact copy of the region its first search
// reached; that must give exactly the searches on the full graph with the region filter (distances, paths,
// ties broken alike), and say when it cannot (a one-way edge out of the reached set into the region).
TEST(RegionGraph, SearchesEqualTheFullGraphWithTheFilter) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    // A 30 x 30 grid with 8 neighbours, equal costs (many ties), some edges removed, some one way.
    const int W = 30;
    Graph g;
    for (int y = 0; y < W; ++y)
      for (int x = 0; x < W; ++x) g.pos.push_back(Eigen::Vector3f(x, y, 0));
    std::uniform_real_distribution<float> u(0, 1);
    for (int y = 0; y < W; ++y)
      for (int x = 0; x < W; ++x) {
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int nx = x + dx, ny = y + dy;
            if ((dx == 0 && dy == 0) || nx < 0 || ny < 0 || nx >= W || ny >= W) continue;
            const float r = u(rng);
            g.targets.push_back(r < 0.1f ? -1 : ny * W + nx);  // -1: an unused slot
            g.costs.push_back(dx != 0 && dy != 0 ? 1.5f : (r < 0.5f ? 1.0f : 1.25f));
          }
        g.offsets.push_back(static_cast<int>(g.targets.size()));
      }
    auto in_region = [&](int v) { return g.pos[v].x() >= 3 && g.pos[v].x() <= 25 && g.pos[v].y() <= 22; };
    const int source = 10 * W + 10;
    DijkstraSearch first;
    first.run(g, source, in_region);
    RegionGraph region;
    region.build(g, first.reached(), in_region);
    std::vector<int> nodes;
    for (int k = 0; k < 8; ++k) nodes.push_back(first.reached()[(k * 97) % first.reached().size()]);
    std::vector<int> local;
    for (int v : nodes) local.push_back(region.local(v));
    ASSERT_EQ(std::count(local.begin(), local.end(), -1), 0);
    // Whatever a node of the reached set leads to within the region was reached too.
    ASSERT_TRUE(region.exact());
    for (size_t i = 0; i < nodes.size(); ++i) {
      DijkstraSearch full, small;
      full.run(g, nodes[i], in_region, kInfCost, nodes);
      small.run(region.graph(), local[i], [](int) { return true; }, kInfCost, local);
      for (size_t j = 0; j < nodes.size(); ++j) {
        EXPECT_EQ(full.dist(nodes[j]), small.dist(local[j]));
        std::vector<int> p = small.path_to(local[j]);
        for (int& v : p) v = region.global(v);
        EXPECT_EQ(full.path_to(nodes[j]), p);
      }
    }
  }
  // A set that is not closed under the region's edges (0 -> 1 -> 2, node 2 allowed but left out) is inexact.
  Graph g;
  for (int i = 0; i < 3; ++i) g.pos.push_back(Eigen::Vector3f(i, 0, 0));
  g.offsets = {0, 1, 2, 2};  // 0 -> 1 -> 2
  g.targets = {1, 2};
  g.costs = {1, 1};
  RegionGraph region;
  region.build(g, {0, 1}, [](int) { return true; });
  EXPECT_FALSE(region.exact());
  region.build(g, {0, 1, 2}, [](int) { return true; });
  EXPECT_TRUE(region.exact());
  EXPECT_EQ(region.local(2), 2);
  region.build(g, {1}, [](int v) { return v == 1; });
  EXPECT_TRUE(region.exact());
  EXPECT_EQ(region.local(0), -1);
  EXPECT_EQ(region.local(-5), -1);
  EXPECT_EQ(region.local(99), -1);
}

}  // namespace
}  // namespace muitare::explore
