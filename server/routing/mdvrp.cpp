#include "server/routing/mdvrp.hpp"

#include <algorithm>
#include <chrono>

#include "server/routing/exact_small.hpp"
#include "server/routing/iterated_search.hpp"
#include "server/routing/problem_check.hpp"
#include "server/routing/route_set.hpp"

namespace muitare::routing {
namespace {

// Keeps the usable part of a warm start: customers in range, not depots, each once, one list per vehicle.
std::vector<std::vector<int>> clean_warm_start(const Problem& p, const std::vector<char>& is_depot) {
  std::vector<std::vector<int>> routes(p.depots.size());
  std::vector<char> seen(p.num_nodes, 0);
  const size_t k = std::min(routes.size(), p.warm_start.size());
  for (size_t r = 0; r < k; ++r) {
    for (int u : p.warm_start[r]) {
      if (u < 0 || u >= p.num_nodes || is_depot[u] || seen[u]) continue;
      seen[u] = 1;
      routes[r].push_back(u);
    }
  }
  return routes;
}

}  // namespace

const char* to_string(SolveStatus status) {
  switch (status) {
    case SolveStatus::kOptimal: return "optimal";
    case SolveStatus::kFeasible: return "feasible";
    case SolveStatus::kNoVehicles: return "no_vehicles";
    case SolveStatus::kInvalidInput: return "invalid_input";
  }
  return "unknown";
}

Solution solve(const Problem& p) {
  const auto start = std::chrono::steady_clock::now();
  Solution s;
  const ProblemCheck check = check_problem(p);
  if (!check.ok()) {
    s.status = check.status;
    s.message = check.message;
    return s;
  }
  const CostView cost{p.cost.data(), p.num_nodes};
  std::vector<char> is_depot(p.num_nodes, 0);
  for (int d : p.depots) is_depot[d] = 1;
  std::vector<int> customers;
  for (int i = 0; i < p.num_nodes; ++i) {
    if (!is_depot[i]) customers.push_back(i);
  }
  const SearchContext ctx = make_context(cost, customers, p.nonempty_routes);

  std::vector<std::vector<int>> routes;
  if (solve_exact(cost, p.depots, customers, p.closed_tours, p.nonempty_routes, routes)) {
    routes = polish(ctx, p.depots, p.closed_tours, routes, p.seed);
    s.status = SolveStatus::kOptimal;
  } else {
    const SearchBudget budget{start, p.time_limit_ms, p.max_iterations};
    const SearchOutcome out = iterated_search(ctx, p.depots, p.closed_tours, clean_warm_start(p, is_depot),
                                              SearchParams{}, budget, p.seed);
    routes = out.routes;
    s.iterations = out.iterations;
    s.status = SolveStatus::kFeasible;
  }
  RouteSet rs(cost, p.depots, p.closed_tours);
  rs.assign(routes);
  s.routes = std::move(routes);
  s.minmax_cost = rs.max_length();
  s.total_cost = rs.total_length();
  s.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return s;
}

}  // namespace muitare::routing
