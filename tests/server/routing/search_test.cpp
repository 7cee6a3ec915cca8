// The search internals on their own: segment costing, the local search criterion, the heuristic alone
// (without the exact shortcut) against brute force, and the exact DP against the heuristic.
#include <gtest/gtest.h>

#include <random>

#include "server/routing/exact_small.hpp"
#include "server/routing/iterated_search.hpp"
#include "server/routing/local_search.hpp"
#include "server/routing/route_set.hpp"
#include "tests/server/routing/routing_test_support.hpp"

namespace muitare::routing {
namespace {

using testing::asymmetric_problem;
using testing::brute_force_minmax;
using testing::customers_of;
using testing::euclidean_problem;
using testing::minmax_of;
using testing::route_cost;

std::vector<std::vector<int>> random_routes(const Problem& p, std::mt19937_64& rng) {
  std::vector<int> cust = customers_of(p);
  std::shuffle(cust.begin(), cust.end(), rng);
  std::vector<std::vector<int>> routes(p.depots.size());
  for (int u : cust) routes[rng() % routes.size()].push_back(u);
  return routes;
}

TEST(RouteSet, ComposedLengthsMatchDirectSumsOnAsymmetricCosts) {
  for (bool closed : {false, true}) {
    const Problem p = asymmetric_problem(20, {0, 1}, closed, 3);
    std::mt19937_64 rng(5);
    RouteSet rs(CostView{p.cost.data(), p.num_nodes}, p.depots, closed);
    const auto routes = random_routes(p, rng);
    rs.assign(routes);
    for (int r = 0; r < 2; ++r) EXPECT_NEAR(rs.length(r), route_cost(p, r, routes[r]), 1e-9);
    const int m0 = rs.last_position(0);
    const int m1 = rs.last_position(1);
    ASSERT_GE(m0, 4);
    ASSERT_GE(m1, 2);
    // Route 0 head, route 1's middle reversed, route 0 tail.
    const Segment segs[3] = {{0, 0, 2}, {1, 1, m1, true}, {0, 3, m0}};
    const std::vector<int> seq = rs.compose_sequence(segs, 3);
    const std::vector<int> as_route(seq.begin() + 1, seq.end());
    EXPECT_NEAR(rs.compose_length(0, segs, 3), route_cost(p, 0, as_route), 1e-9);
  }
}

TEST(LocalSearch, NeverLengthensTheLongestRouteAndStaysFeasible) {
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const Problem p = seed % 2 ? euclidean_problem(60, {0, 1, 2}, seed % 3 == 0, seed)
                               : asymmetric_problem(60, {0, 0, 4}, seed % 3 == 0, seed);
    std::mt19937_64 rng(seed);
    const auto customers = customers_of(p);
    const CostView cost{p.cost.data(), p.num_nodes};
    const SearchContext ctx = make_context(cost, customers, false);
    RouteSet rs(cost, p.depots, p.closed_tours);
    rs.assign(random_routes(p, rng));
    const double before = rs.max_length();
    LocalSearch ls(ctx);
    Rng search_rng(seed);
    EXPECT_GT(ls.run(rs, search_rng, Deadline()), 0);
    EXPECT_LE(rs.max_length(), before);
    EXPECT_LT(rs.max_length(), 0.8 * before);  // random routes are far from a local optimum
    std::vector<int> count(p.num_nodes, 0);
    for (const auto& r : rs.customers()) {
      for (int u : r) ++count[u];
    }
    for (int u : customers) EXPECT_EQ(count[u], 1);
    EXPECT_NEAR(rs.max_length(), minmax_of(p, rs.customers()), 1e-6);
  }
}

// The heuristic alone (no exact shortcut) finds the brute-force optimum on small instances.
TEST(IteratedSearch, FindsBruteForceOptimaOnSmallInstances) {
  struct Case {
    int nodes;
    std::vector<int> depots;
    bool closed;
    bool asymmetric;
  };
  const std::vector<Case> cases = {
      {10, {0, 1}, false, false}, {10, {0, 0}, true, false}, {11, {0, 1, 2}, true, true},
      {11, {0, 5, 6}, false, true}, {9, {0}, true, true},   {11, {0, 0, 0}, true, false},
  };
  int solved = 0;
  int total = 0;
  for (size_t ci = 0; ci < cases.size(); ++ci) {
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      const Case& c = cases[ci];
      const Problem p = c.asymmetric ? asymmetric_problem(c.nodes, c.depots, c.closed, seed)
                                     : euclidean_problem(c.nodes, c.depots, c.closed, seed);
      const CostView cost{p.cost.data(), p.num_nodes};
      const SearchContext ctx = make_context(cost, customers_of(p), false);
      const SearchBudget budget{std::chrono::steady_clock::now(), 60000, 300};
      const SearchOutcome out = iterated_search(ctx, p.depots, p.closed_tours, {}, SearchParams{}, budget, seed);
      const double optimum = brute_force_minmax(p);
      const double found = minmax_of(p, out.routes);
      EXPECT_GE(found, optimum - 1e-9);
      ++total;
      if (found <= optimum + 1e-9) ++solved;
      EXPECT_LE(found, optimum * 1.02 + 1e-9) << "case " << ci << " seed " << seed;
    }
  }
  // A heuristic may miss an optimum now and then, but not often on problems this small.
  EXPECT_GE(solved, total - 1) << solved << " of " << total << " optimal";
}

TEST(ExactSmall, AgreesWithTheHeuristicAtTenCustomers) {
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const Problem p = asymmetric_problem(12, {0, 1}, seed == 2, seed);
    const CostView cost{p.cost.data(), p.num_nodes};
    std::vector<std::vector<int>> exact;
    ASSERT_TRUE(solve_exact(cost, p.depots, customers_of(p), p.closed_tours, false, exact));
    const SearchContext ctx = make_context(cost, customers_of(p), false);
    const SearchBudget budget{std::chrono::steady_clock::now(), 60000, 400};
    const SearchOutcome out = iterated_search(ctx, p.depots, p.closed_tours, {}, SearchParams{}, budget, seed);
    // The exact value is a lower bound for any heuristic solution, and a good heuristic reaches it.
    EXPECT_LE(minmax_of(p, exact), minmax_of(p, out.routes) + 1e-9);
    EXPECT_NEAR(minmax_of(p, exact), minmax_of(p, out.routes), 0.02 * minmax_of(p, exact));
  }
}

TEST(ExactSmall, RefusesLargeOrInfeasibleProblems) {
  const Problem big = euclidean_problem(kExactMaxCustomers + 2, {0}, true, 1);
  std::vector<std::vector<int>> routes;
  EXPECT_FALSE(solve_exact(CostView{big.cost.data(), big.num_nodes}, big.depots, customers_of(big), true, false,
                           routes));
  const Problem few = euclidean_problem(3, {0, 0, 0}, true, 1);
  EXPECT_FALSE(solve_exact(CostView{few.cost.data(), few.num_nodes}, few.depots, customers_of(few), true, true,
                           routes));
}

}  // namespace
}  // namespace muitare::routing
