// The public solve(): feasibility, optimality against brute force, bad input, warm start, determinism.
#include "server/routing/mdvrp.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <set>

#include "tests/server/routing/routing_test_support.hpp"

namespace muitare::routing {
namespace {

using testing::asymmetric_problem;
using testing::brute_force_minmax;
using testing::customers_of;
using testing::euclidean_problem;
using testing::minmax_of;
using testing::route_cost;

// Every customer exactly once, no depot in a route, one route per vehicle, reported costs are right.
void expect_feasible(const Problem& p, const Solution& s) {
  ASSERT_TRUE(s.status == SolveStatus::kOptimal || s.status == SolveStatus::kFeasible) << s.message;
  ASSERT_EQ(s.routes.size(), p.depots.size());
  std::vector<int> seen(p.num_nodes, 0);
  for (const auto& r : s.routes) {
    if (p.nonempty_routes) {
      EXPECT_FALSE(r.empty());
    }
    for (int u : r) {
      ASSERT_GE(u, 0);
      ASSERT_LT(u, p.num_nodes);
      ++seen[u];
    }
  }
  const std::set<int> depots(p.depots.begin(), p.depots.end());
  for (int i = 0; i < p.num_nodes; ++i) EXPECT_EQ(seen[i], depots.count(i) ? 0 : 1) << "node " << i;
  double total = 0.0;
  for (size_t v = 0; v < s.routes.size(); ++v) total += route_cost(p, static_cast<int>(v), s.routes[v]);
  EXPECT_NEAR(s.minmax_cost, minmax_of(p, s.routes), 1e-9 * (1 + s.minmax_cost));
  EXPECT_NEAR(s.total_cost, total, 1e-9 * (1 + total));
}

struct Case {
  int nodes;
  std::vector<int> depots;
  bool closed;
  bool asymmetric;
};

Problem make(const Case& c, uint64_t seed) {
  return c.asymmetric ? asymmetric_problem(c.nodes, c.depots, c.closed, seed)
                      : euclidean_problem(c.nodes, c.depots, c.closed, seed);
}

// <= 10 customers go to the exact dynamic program: it must match the brute force and say kOptimal.
TEST(RoutingSolve, SmallProblemsAreOptimalAgainstBruteForce) {
  const std::vector<Case> cases = {
      {7, {0}, true, false},       {8, {0, 0}, true, false},    {8, {0, 1}, false, false},
      {9, {0, 1, 2}, false, true}, {9, {0, 4, 8}, true, true},  {8, {3, 3, 5}, false, false},
      {10, {0, 1}, true, true},    {10, {2, 7}, false, true},   {6, {0, 1, 2, 3}, true, false},
  };
  for (size_t ci = 0; ci < cases.size(); ++ci) {
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      const Problem p = make(cases[ci], seed);
      const Solution s = solve(p);
      SCOPED_TRACE("case " + std::to_string(ci) + " seed " + std::to_string(seed));
      expect_feasible(p, s);
      EXPECT_EQ(s.status, SolveStatus::kOptimal);
      EXPECT_NEAR(s.minmax_cost, brute_force_minmax(p), 1e-9 * (1 + s.minmax_cost));
    }
  }
}

TEST(RoutingSolve, NonemptyRoutesRespectedByExactSolver) {
  Problem p = euclidean_problem(8, {0, 0, 0, 0}, true, 3);
  p.nonempty_routes = true;
  const Solution s = solve(p);
  expect_feasible(p, s);
  EXPECT_NEAR(s.minmax_cost, brute_force_minmax(p), 1e-9 * (1 + s.minmax_cost));
}

TEST(RoutingSolve, LargerProblemsFeasibleOpenAndClosedSymmetricAndAsymmetric) {
  const std::vector<Case> cases = {
      {60, {0, 1, 2}, false, false}, {60, {0, 0, 0, 0, 0}, true, false},
      {50, {5, 9}, false, true},     {50, {5, 9, 11}, true, true},
      {40, {0}, true, false},        {25, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, false, false},
  };
  for (size_t ci = 0; ci < cases.size(); ++ci) {
    Problem p = make(cases[ci], 11 + ci);
    p.max_iterations = 20;     // an iteration budget, so a slow (sanitizer, loaded) machine still searches
    p.time_limit_ms = 60000;
    const Solution s = solve(p);
    SCOPED_TRACE("case " + std::to_string(ci));
    expect_feasible(p, s);
    EXPECT_EQ(s.status, SolveStatus::kFeasible);
    EXPECT_EQ(s.iterations, 20);
  }
}

TEST(RoutingSolve, OpenPathsNeverCostMoreThanClosedTours) {
  Problem closed = euclidean_problem(40, {0, 1, 2}, true, 5);
  Problem open = closed;
  open.closed_tours = false;
  closed.max_iterations = open.max_iterations = 300;
  closed.time_limit_ms = open.time_limit_ms = 5000;
  const Solution sc = solve(closed);
  const Solution so = solve(open);
  expect_feasible(closed, sc);
  expect_feasible(open, so);
  EXPECT_LT(so.minmax_cost, sc.minmax_cost);
}

TEST(RoutingSolve, DeterministicForASeedWithAnIterationBudget) {
  Problem p = asymmetric_problem(70, {0, 1, 2, 3}, false, 21);
  p.max_iterations = 150;
  p.time_limit_ms = 60000;  // the iteration budget ends the search, not the clock
  const Solution a = solve(p);
  const Solution b = solve(p);
  expect_feasible(p, a);
  EXPECT_EQ(a.routes, b.routes);
  EXPECT_EQ(a.minmax_cost, b.minmax_cost);
  EXPECT_EQ(a.iterations, 150);
}

TEST(RoutingSolve, RespectsTheTimeLimit) {
  Problem p = euclidean_problem(250, {0, 0, 0}, true, 8);
  p.time_limit_ms = 50;
  const Solution s = solve(p);
  expect_feasible(p, s);
  EXPECT_LT(s.ms, 50 + 250);  // generous: the machine is shared; the search checks the clock every step
}

TEST(RoutingSolve, LargeProblemStaysFeasibleAndBounded) {
  Problem p = euclidean_problem(1500, {0, 1, 2, 3, 4}, false, 12);
  p.time_limit_ms = 100;
  const Solution s = solve(p);
  expect_feasible(p, s);
  EXPECT_LT(s.ms, 3000);  // construction is O(n^2); the search stops at the deadline
}

TEST(RoutingSolve, ZeroTimeLimitStillGivesAFeasiblePlan) {
  Problem p = euclidean_problem(80, {0, 1}, false, 4);
  p.time_limit_ms = 0;
  const Solution s = solve(p);
  expect_feasible(p, s);
}

TEST(RoutingSolve, WarmStartIsNeverMadeWorse) {
  Problem p = euclidean_problem(90, {0, 1, 2}, false, 9);
  p.time_limit_ms = 100;
  const Solution first = solve(p);
  expect_feasible(p, first);
  Problem again = p;
  again.warm_start = first.routes;
  again.time_limit_ms = 0;
  again.seed = 77;
  const Solution second = solve(again);
  expect_feasible(again, second);
  EXPECT_LE(second.minmax_cost, first.minmax_cost + 1e-9);
}

TEST(RoutingSolve, StaleWarmStartIsCleanedUp) {
  Problem p = euclidean_problem(30, {0, 1}, false, 2);
  p.time_limit_ms = 10;
  // Out-of-range ids, depot nodes, repeats, a missing customer, more routes than vehicles.
  p.warm_start = {{5, 5, -3, 0, 1, 400, 7}, {8, 9, 7}, {10, 11}};
  const Solution s = solve(p);
  expect_feasible(p, s);
}

TEST(RoutingSolve, OnlyDepotsGivesEmptyOptimalRoutes) {
  Problem p = euclidean_problem(3, {0, 1, 2}, true, 1);
  const Solution s = solve(p);
  expect_feasible(p, s);
  EXPECT_EQ(s.status, SolveStatus::kOptimal);
  EXPECT_EQ(s.minmax_cost, 0.0);
}

TEST(RoutingSolve, ManyVehiclesAtOneDepotKeepRoutesNonempty) {
  Problem p = euclidean_problem(31, std::vector<int>(20, 0), true, 6);
  p.nonempty_routes = true;
  p.time_limit_ms = 50;
  const Solution s = solve(p);
  expect_feasible(p, s);
}

TEST(RoutingSolveBadInput, NoVehicles) {
  Problem p = euclidean_problem(5, {}, true, 1);
  const Solution s = solve(p);
  EXPECT_EQ(s.status, SolveStatus::kNoVehicles);
  EXPECT_FALSE(s.message.empty());
  EXPECT_TRUE(s.routes.empty());
}

TEST(RoutingSolveBadInput, BadCostValues) {
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity(), -1.0, 1e300}) {
    Problem p = euclidean_problem(15, {0, 1}, false, 1);
    p.cost[3 * 15 + 7] = bad;
    const Solution s = solve(p);
    EXPECT_EQ(s.status, SolveStatus::kInvalidInput);
    EXPECT_NE(s.message.find("from 3 to 7"), std::string::npos) << s.message;
  }
}

TEST(RoutingSolveBadInput, DiagonalIsIgnored) {
  Problem p = euclidean_problem(6, {0}, true, 1);
  p.cost[2 * 6 + 2] = std::nan("");
  const Solution s = solve(p);
  expect_feasible(p, s);
}

TEST(RoutingSolveBadInput, SizeMismatchAndRanges) {
  Problem p = euclidean_problem(10, {0, 1}, false, 1);
  {
    Problem q = p;
    q.cost.pop_back();
    EXPECT_EQ(solve(q).status, SolveStatus::kInvalidInput);
  }
  {
    Problem q = p;
    q.num_nodes = 11;
    EXPECT_EQ(solve(q).status, SolveStatus::kInvalidInput);
  }
  {
    Problem q = p;
    q.num_nodes = 0;
    q.cost.clear();
    EXPECT_EQ(solve(q).status, SolveStatus::kInvalidInput);
  }
  {
    Problem q = p;
    q.num_nodes = -4;
    EXPECT_EQ(solve(q).status, SolveStatus::kInvalidInput);
  }
  for (int bad_depot : {-1, 10, 1 << 30}) {
    Problem q = p;
    q.depots = {0, bad_depot};
    const Solution s = solve(q);
    EXPECT_EQ(s.status, SolveStatus::kInvalidInput);
    EXPECT_NE(s.message.find("vehicle 1"), std::string::npos) << s.message;
  }
  {
    Problem q = p;
    q.time_limit_ms = -1;
    EXPECT_EQ(solve(q).status, SolveStatus::kInvalidInput);
  }
  {
    Problem q = p;
    q.max_iterations = -1;
    EXPECT_EQ(solve(q).status, SolveStatus::kInvalidInput);
  }
  {
    Problem q = euclidean_problem(4, {0, 0, 0, 0, 0}, true, 1);
    q.nonempty_routes = true;  // 3 customers cannot fill 5 routes
    EXPECT_EQ(solve(q).status, SolveStatus::kInvalidInput);
  }
}

TEST(RoutingSolveBadInput, StatusNames) {
  EXPECT_STREQ(to_string(SolveStatus::kOptimal), "optimal");
  EXPECT_STREQ(to_string(SolveStatus::kFeasible), "feasible");
  EXPECT_STREQ(to_string(SolveStatus::kNoVehicles), "no_vehicles");
  EXPECT_STREQ(to_string(SolveStatus::kInvalidInput), "invalid_input");
}

}  // namespace
}  // namespace muitare::routing
