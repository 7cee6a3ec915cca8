// The metaheuristic around the local search: start from a warm start or a min-max cheapest-insertion
// construction, then repeat ruin-and-recreate + local search, accepting candidates by simulated annealing
// on minmax + total_weight * total, and keep the lexicographically best (minmax, total) solution.
#pragma once

#include <chrono>
#include <vector>

#include "server/routing/ruin_recreate.hpp"
#include "server/routing/search_context.hpp"

namespace muitare::routing {

struct SearchParams {
  RuinParams ruin;
  int granularity = 10;
  double start_temperature = 0.3;   // times the mean arc cost of the first solution
  double end_temperature = 0.005;   // times the mean arc cost of the first solution
  double warm_start_temperature = 0.03;  // start temperature when most customers come from a warm start
  double total_weight = 0.05;       // weight of the total cost in the annealing criterion, per vehicle
  int min_stall_iterations = 500;   // stop after max(this, per_customer * customers) iterations without
  int stall_iterations_per_customer = 50;  // a new best solution
};

struct SearchBudget {
  std::chrono::steady_clock::time_point start;
  int time_limit_ms = 100;
  int max_iterations = 0;  // 0: until the time limit
};

struct SearchOutcome {
  std::vector<std::vector<int>> routes;
  int iterations = 0;
};

// `initial` holds routes of valid customers (each at most once); missing customers are inserted.
SearchOutcome iterated_search(const SearchContext& ctx, const std::vector<int>& depots, bool closed,
                              const std::vector<std::vector<int>>& initial, const SearchParams& params,
                              const SearchBudget& budget, uint64_t seed);

// Only the local search, from given complete routes (used to polish exact solutions' totals).
std::vector<std::vector<int>> polish(const SearchContext& ctx, const std::vector<int>& depots, bool closed,
                                     const std::vector<std::vector<int>>& routes, uint64_t seed);

}  // namespace muitare::routing
