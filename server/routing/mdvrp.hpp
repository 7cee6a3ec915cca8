// Min-max multi-depot vehicle routing: K vehicles, each starting at its own depot node, visit every other
// node exactly once; the objective is the cost of the longest route (MUI-TARE eq. 4, min-max).
// Pure algorithm core: values in, a Solution out; no I/O, no threads, deterministic for a seed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace muitare::routing {

struct Problem {
  int num_nodes = 0;               // nodes 0..n-1
  std::vector<double> cost;        // n*n row-major: cost[i*n + j] is the cost from i to j; may be asymmetric
  std::vector<int> depots;         // start node of each vehicle (size K); depot nodes are not customers
  bool closed_tours = false;       // true: each route returns to its own depot; false: open paths
  int time_limit_ms = 100;
  uint64_t seed = 1;
  std::vector<std::vector<int>> warm_start;  // optional: previous routes (customer nodes per vehicle)
  // Additions beyond the agreed API (defaults keep the agreed behaviour):
  int max_iterations = 0;          // > 0: stop after this many search iterations (reproducible runs)
  bool nonempty_routes = false;    // true: every vehicle visits at least one customer (mTSP benchmarks)
};

enum class SolveStatus { kOptimal, kFeasible, kNoVehicles, kInvalidInput };

struct Solution {
  SolveStatus status = SolveStatus::kInvalidInput;
  std::string message;                  // why, when not feasible
  std::vector<std::vector<int>> routes; // per vehicle: customer nodes in visiting order (depot excluded)
  double minmax_cost = 0;               // the longest route's cost (the objective)
  double total_cost = 0;
  double ms = 0;
  int iterations = 0;
};

// Min-max objective, single thread. Deterministic for a seed when the search ends on max_iterations
// rather than on the clock (a run cut by time_limit_ms depends on how many iterations fit).
// Problems with at most 10 customers (and K * 3^customers <= 2.5e5) are solved exactly (status
// kOptimal); larger ones by iterated
// local search (kFeasible). Invalid input gives kInvalidInput or kNoVehicles and a message, never a crash.
// A warm start may be stale: unknown, depot or repeated nodes in it are dropped, missing customers inserted.
Solution solve(const Problem& problem);

// Human-readable name of a status ("optimal", "feasible", "no_vehicles", "invalid_input").
const char* to_string(SolveStatus status);

}  // namespace muitare::routing
