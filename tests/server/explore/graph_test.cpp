// Shortest paths (A* against Dijkstra), the traversability graph and roadmap on constructed worlds, the small
// open-path TSP against brute force and the set cover.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "server/explore/graph/nav_graph.hpp"
#include "server/explore/local/open_path_tsp.hpp"
#include "server/explore/local/set_cover.hpp"
#include "synthetic_world.hpp"

namespace muitare::explore {
namespace {

Graph random_geometric_graph(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0, 50);
  Graph g;
  for (int i = 0; i < n; ++i) g.pos.emplace_back(u(rng), u(rng), 0);
  g.offsets.assign(1, 0);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const float d = (g.pos[i] - g.pos[j]).norm();
      if (i != j && d < 7) {
        g.targets.push_back(j);
        g.costs.push_back(d * (1.0f + 0.5f * static_cast<float>((i * 31 + j * 17) % 5) / 5));  // asymmetric
      }
    }
    g.offsets.push_back(static_cast<int>(g.targets.size()));
  }
  return g;
}

TEST(Graph, AStarMatchesDijkstra) {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const Graph g = random_geometric_graph(300, seed);
    DijkstraSearch d;
    for (int s : {0, 17, 123}) {
      d.run_all(g, s);
      for (int t = 0; t < g.size(); t += 7) {
        float len = 0;
        const std::vector<int> path = astar(g, s, t, &len);
        if (d.dist(t) == kInfCost) {
          EXPECT_TRUE(path.empty());
          continue;
        }
        ASSERT_FALSE(path.empty());
        EXPECT_NEAR(len, d.dist(t), 1e-3);
        EXPECT_EQ(path.front(), s);
        EXPECT_EQ(path.back(), t);
        float sum = 0;  // the path's edges exist and add up
        for (size_t k = 1; k < path.size(); ++k) {
          float c = kInfCost;
          for (int e = g.offsets[path[k - 1]]; e < g.offsets[path[k - 1] + 1]; ++e)
            if (g.targets[e] == path[k]) c = std::min(c, g.costs[e]);
          sum += c;
        }
        EXPECT_NEAR(sum, len, 1e-3);
      }
    }
  }
}

TEST(Graph, DijkstraStopsAtTargetsAndRespectsTheFilter) {
  const Graph g = random_geometric_graph(200, 9);
  DijkstraSearch full, early;
  full.run_all(g, 0);
  early.run(g, 0, [](int) { return true; }, kInfCost, {5, 9});
  for (int t : {5, 9})
    if (full.dist(t) < kInfCost) {
      EXPECT_FLOAT_EQ(early.dist(t), full.dist(t));
    }
  DijkstraSearch left;
  left.run(g, 0, [&](int v) { return g.pos[v].x() < 25; });
  for (int v : left.reached()) EXPECT_TRUE(v == 0 || g.pos[v].x() < 25);
  EXPECT_TRUE(astar(g, -1, 3).empty());
  EXPECT_TRUE(astar(g, 0, g.size()).empty());
}

// Two floors without a ramp: no path between them; with the ramp world, a path up.
TEST(NavGraph, FloorsConnectOnlyThroughTheRamp) {
  for (bool with_ramp : {false, true}) {
    test::SyntheticWorld world = test::SyntheticWorld::two_floors();
    if (!with_ramp) world.boxes.erase(world.boxes.begin() + 2);  // the ramp
    WorldModel w(ExploreConfig{});
    test::Lidar lidar;
    lidar.azimuth_step_deg = 1;
    for (double x = 3; x <= 27; x += 1.0) {  // along the ramp's lane, then on the deck
      for (const Eigen::Vector3d& p : {Eigen::Vector3d(x, 6, 1), Eigen::Vector3d(x, 2, 1 + 3.5 * std::clamp((x - 4) / 20, 0.0, 1.0)),
                                       Eigen::Vector3d(x, 14, 4.5)}) {
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        T.translation() = p;
        w.add_scan(T, world.scan(T, lidar, 12, nullptr));
      }
    }
    w.update();
    const NavGraph nav = build_nav_graph(w);
    const int down = nav.find_node({10, 6, 1}, 2.5, 0.5, 2), up = nav.find_node({10, 14, 4.5}, 2.5, 0.5, 2);
    ASSERT_GE(down, 0);
    ASSERT_GE(up, 0);
    EXPECT_NEAR(nav.graph.pos[up].z(), 3.5, 0.05);
    float len = 0;
    const std::vector<int> path = astar(nav.graph, down, up, &len);
    EXPECT_EQ(!path.empty(), with_ramp);
    const Roadmap rm = build_roadmap(nav, 4);
    DijkstraSearch d;
    d.run_all(rm.graph, rm.node_of_fine[down]);
    EXPECT_EQ(d.dist(rm.node_of_fine[up]) < kInfCost, with_ramp);
    if (with_ramp) {
      EXPECT_GT(len, 20.0f);  // up the 20 m ramp, not straight through the deck
      EXPECT_GT(d.dist(rm.node_of_fine[up]), 0.7f * len);
    }
  }
}

// A lower floor and an upper deck joined at x = 20, either by a ramp of a given run or by a bare step: the
// traversability graph joins the levels only when the slope (max_slope_deg) or the step (max_step_m) allows.
bool levels_joined(double deck_height, double ramp_run, ExploreConfig cfg = {}) {
  test::SyntheticWorld world;
  auto slab = [](double x0, double x1, double z_top) {
    test::Box b;
    b.center = Eigen::Vector3d((x0 + x1) / 2, 4, z_top - 0.15);
    b.half = Eigen::Vector3d((x1 - x0) / 2, 5, 0.15);
    return b;
  };
  world.boxes.push_back(slab(-1, 31, 0.0));
  world.boxes.push_back(slab(20, 31, deck_height));
  if (ramp_run > 0) {
    const double angle = std::atan2(deck_height, ramp_run);
    test::Box ramp;
    ramp.half = Eigen::Vector3d(std::hypot(ramp_run, deck_height) / 2, 5, 0.15);
    ramp.center = Eigen::Vector3d(20 - ramp_run / 2, 4, deck_height / 2 - 0.15 * std::cos(angle));
    ramp.pitch = -angle;
    world.boxes.push_back(ramp);
  }
  cfg.limit_surface_slope = true;
  WorldModel w(cfg);
  test::Lidar lidar;
  lidar.azimuth_step_deg = 1;
  for (double x = 1; x <= 29; x += 1.0) {
    const double ground = x >= 20 ? deck_height : (ramp_run > 0 ? deck_height * std::max(0.0, 1 - (20 - x) / ramp_run) : 0);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(x, 4, ground + 0.72);
    w.add_scan(T, world.scan(T, lidar, 12, nullptr));
  }
  w.update();
  const NavGraph nav = build_nav_graph(w);
  const int lower = nav.find_node({3, 4, 0.72}, 1.0, 0.5, 2), upper = nav.find_node({27, 4, deck_height + 0.72}, 1.0, 0.5, 2);
  EXPECT_GE(lower, 0);
  EXPECT_GE(upper, 0);
  if (lower < 0 || upper < 0) return false;
  EXPECT_NEAR(nav.graph.pos[upper].z(), deck_height, 0.1);
  return !astar(nav.graph, lower, upper).empty();
}

TEST(NavGraph, RampWithinSlopeLimitJoinsLevels) { EXPECT_TRUE(levels_joined(2.0, 12.0)); }    // 9.5 degrees
TEST(NavGraph, TooSteepRampDoesNotJoinLevels) { EXPECT_FALSE(levels_joined(2.0, 2.6)); }     // 37.6 degrees
TEST(NavGraph, SlopeAboveLimitDoesNotJoinLevels) { EXPECT_FALSE(levels_joined(2.0, 3.46)); }  // 30 degrees > 25
TEST(NavGraph, SlopeJustWithinLimitJoinsLevels) { EXPECT_TRUE(levels_joined(2.0, 5.5)); }    // 20 degrees
TEST(NavGraph, StepAboveLimitDoesNotJoinLevels) { EXPECT_FALSE(levels_joined(0.5, 0)); }     // 0.5 m > 0.35 m
TEST(NavGraph, LowStepJoinsLevels) { EXPECT_TRUE(levels_joined(0.2, 0)); }                   // 0.2 m <= 0.35 m

// The simulator's vehicle (0.12 m skids, body 0.095 m above the ground, 15 degrees stable): a 0.1 m step
// limit and 18 degrees of slope. A kerb between the step limit and what the slope limit would pass over one
// column (0.5 m x tan 18 = 0.16 m; 0.23 m on a diagonal) is no slope: the ground is flat on both sides.
ExploreConfig vehicle() {
  ExploreConfig c;
  c.max_step_m = 0.1;
  c.max_slope_deg = 18;
  return c;
}
TEST(NavGraphVehicle, GarageRampJoinsLevels) { EXPECT_TRUE(levels_joined(3.2, 18.0, vehicle())); }   // 10 degrees
TEST(NavGraphVehicle, SixteenDegreesJoinLevels) { EXPECT_TRUE(levels_joined(2.0, 7.0, vehicle())); }  // 15.9
TEST(NavGraphVehicle, SteeperThanTheVehicleDoesNotJoinLevels) { EXPECT_FALSE(levels_joined(2.0, 4.0, vehicle())); }  // 26.6
TEST(NavGraphVehicle, KerbBetweenStepAndSlopeLimitIsAStep) { EXPECT_FALSE(levels_joined(0.15, 0, vehicle())); }
TEST(NavGraphVehicle, LowStepJoinsLevels) { EXPECT_TRUE(levels_joined(0.07, 0, vehicle())); }

TEST(OpenPathTsp, NearOptimalAgainstBruteForce) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 20);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 3 + trial % 6;
    const bool fixed_end = trial % 2 == 0;
    std::vector<Eigen::Vector2d> p(n);
    for (auto& q : p) q = {u(rng), u(rng)};
    std::vector<double> d(n * n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) d[i * n + j] = (p[i] - p[j]).norm();
    const std::vector<int> order = solve_open_path(d, n, fixed_end);
    ASSERT_EQ(static_cast<int>(order.size()), n);
    EXPECT_EQ(order.front(), 0);
    if (fixed_end) {
      EXPECT_EQ(order.back(), n - 1);
    }
    std::vector<int> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    for (int i = 0; i < n; ++i) EXPECT_EQ(sorted[i], i);
    std::vector<int> perm(n);
    std::iota(perm.begin(), perm.end(), 0);
    double best = 1e300;
    do {
      if (perm[0] != 0 || (fixed_end && perm[n - 1] != n - 1)) continue;
      best = std::min(best, path_cost(d, n, perm));
    } while (std::next_permutation(perm.begin(), perm.end()));
    EXPECT_LE(path_cost(d, n, order), best * 1.05 + 1e-9) << "n " << n;
  }
}

TEST(SetCover, CoversEverythingCoverableAndTakesForcedFirst) {
  const std::vector<std::vector<int>> sets{{0, 1, 2}, {2, 3}, {4}, {0, 4, 5}, {}};
  const std::vector<int> w(6, 1);
  std::mt19937_64 rng(1);
  const SetCoverResult r = greedy_set_cover(sets, w, 1, 2, 10, rng, {2});
  ASSERT_FALSE(r.chosen.empty());
  EXPECT_EQ(r.chosen[0], 2);
  EXPECT_EQ(r.covered_weight, 6);
  std::mt19937_64 rng2(1);
  const SetCoverResult g = greedy_set_cover(sets, w, 1, 1, 10, rng2);
  EXPECT_EQ(g.chosen.front(), 0);  // largest gain first (tie with set 3 broken by id)
  EXPECT_EQ(g.covered_weight, 6);
  std::mt19937_64 rng3(1);
  EXPECT_TRUE(greedy_set_cover(sets, w, 4, 1, 10, rng3).chosen.empty());  // no set adds 4
  std::mt19937_64 rng4(1);
  EXPECT_EQ(greedy_set_cover(sets, w, 1, 1, 1, rng4).chosen.size(), 1u);
}

}  // namespace
}  // namespace muitare::explore

namespace muitare::explore {
namespace {

// Three nodes in a row in one block: 0 <-> 1 both ways, 1 -> 2 one way only (2 cannot go back, as into a
// node judged from one side). A patch joined through the one-way edge would let the global planner route
// from 2 to 0, which no traversability path does (session 8, loop/3 mtare: an agent sent back and forth for
// 200 s, the A* to its route's next waypoint failing). The patches are {0, 1} and {2}; the roadmap edge goes
// from the first to the second only.
TEST(NavGraph, AOneWayEdgeDoesNotJoinAPatchAndTheRoadmapKeepsItsDirection) {
  NavGraph nav;
  const int n = 3;
  nav.res = 0.5;
  nav.graph.pos = {Eigen::Vector3f(0.25f, 0.25f, 0), Eigen::Vector3f(0.75f, 0.25f, 0), Eigen::Vector3f(1.25f, 0.25f, 0)};
  nav.graph.offsets.resize(n + 1);
  for (int u = 0; u <= n; ++u) nav.graph.offsets[u] = NavGraph::kSlots * u;
  nav.graph.targets.assign(NavGraph::kSlots * n, -1);
  nav.graph.costs.assign(NavGraph::kSlots * n, 0.0f);
  auto edge = [&](int u, int slot, int v) {
    nav.graph.targets[NavGraph::kSlots * u + slot] = v;
    nav.graph.costs[NavGraph::kSlots * u + slot] = 0.5f;
  };
  edge(0, 0, 1);
  edge(1, 4, 0);
  edge(1, 0, 2);  // no 2 -> 1
  nav.ix = {0, 1, 2};
  nav.iy = {0, 0, 0};
  nav.alive.assign(n, 1);
  nav.frontier.assign(n, 0);
  nav.near_obstacle.assign(n, 0);
  nav.steep.assign(n, 0);
  nav.tight.assign(n, 0);
  nav.live = n;
  const Roadmap rm = build_roadmap(nav, 8);
  ASSERT_EQ(rm.graph.size(), 2) << "the one-way edge does not join a patch";
  EXPECT_EQ(rm.node_of_fine[0], rm.node_of_fine[1]);
  EXPECT_NE(rm.node_of_fine[1], rm.node_of_fine[2]);
  const int a = rm.node_of_fine[0], b = rm.node_of_fine[2];
  EXPECT_TRUE(has_edge(rm.graph, a, b)) << "the roadmap goes where the traversability graph goes";
  EXPECT_FALSE(has_edge(rm.graph, b, a)) << "and not back";
  EXPECT_TRUE(astar(rm.graph, b, a).empty());
  EXPECT_TRUE(astar(nav.graph, 2, 0).empty());
}

}  // namespace
}  // namespace muitare::explore
