// What every search step shares: the granular neighbour lists, the random generator, the deadline.
#pragma once

#include <chrono>
#include <cstdint>
#include <random>
#include <vector>

#include "server/routing/route_set.hpp"

namespace muitare::routing {

using Rng = std::mt19937_64;

// Wall-clock bound of a search; a default-constructed deadline never passes.
class Deadline {
 public:
  Deadline() = default;
  explicit Deadline(std::chrono::steady_clock::time_point end) : end_(end), bounded_(true) {}
  bool passed() const { return bounded_ && std::chrono::steady_clock::now() >= end_; }

 private:
  std::chrono::steady_clock::time_point end_{};
  bool bounded_ = false;
};

// Length of the per-node neighbour lists: the local search reads the first `granularity` (10) entries,
// the ruin step walks further to find strings in several routes.
constexpr int kNearListSize = 64;

struct SearchContext {
  CostView cost;
  std::vector<int> customers;                 // every customer node
  std::vector<std::vector<int>> near;         // per node: the nearest kNearListSize customers, nearest first
  int granularity = 10;                       // local search looks at the first `granularity` of near[u]
  bool nonempty_routes = false;               // every vehicle must keep at least one customer
};

// Builds the sorted neighbour lists. Proximity is min(c(u,v), c(v,u)) so asymmetric costs still give
// a useful notion of "close".
SearchContext make_context(CostView cost, const std::vector<int>& customers, bool nonempty_routes);

// Objective of a route set, compared lexicographically: the longest route first, then the total.
struct Objective {
  double minmax = 0;
  double total = 0;
};
inline Objective objective(const RouteSet& rs) { return {rs.max_length(), rs.total_length()}; }
inline bool better(const Objective& a, const Objective& b) {
  const double eps = 1e-9 * (1.0 + b.minmax);
  if (a.minmax < b.minmax - eps) return true;
  if (a.minmax > b.minmax + eps) return false;
  return a.total < b.total - 1e-9 * (1.0 + b.total);
}

}  // namespace muitare::routing
