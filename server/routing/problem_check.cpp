#include "server/routing/problem_check.hpp"

#include <cmath>
#include <vector>

namespace muitare::routing {
namespace {

// Route sums of costs up to this stay far from overflow for any n that fits in memory.
constexpr double kMaxCost = 1e100;

ProblemCheck invalid(std::string message) { return {SolveStatus::kInvalidInput, std::move(message)}; }

}  // namespace

ProblemCheck check_problem(const Problem& p) {
  if (p.depots.empty()) return {SolveStatus::kNoVehicles, "no vehicles: depots is empty"};
  if (p.num_nodes <= 0) return invalid("num_nodes must be positive, got " + std::to_string(p.num_nodes));
  const size_t n = static_cast<size_t>(p.num_nodes);
  if (p.cost.size() != n * n) {
    return invalid("cost has " + std::to_string(p.cost.size()) + " entries, expected num_nodes^2 = " +
                   std::to_string(n * n));
  }
  std::vector<char> is_depot(n, 0);
  for (size_t v = 0; v < p.depots.size(); ++v) {
    const int d = p.depots[v];
    if (d < 0 || static_cast<size_t>(d) >= n) {
      return invalid("depot of vehicle " + std::to_string(v) + " is node " + std::to_string(d) +
                     ", outside 0.." + std::to_string(n - 1));
    }
    is_depot[d] = 1;
  }
  // The diagonal is never used (no arc from a node to itself), so only off-diagonal entries are checked.
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n; ++j) {
      if (i == j) continue;
      const double c = p.cost[i * n + j];
      if (std::isnan(c) || std::isinf(c) || c < 0 || c > kMaxCost) {
        const char* what = std::isnan(c) ? "NaN" : (std::isinf(c) ? "infinite" : (c < 0 ? "negative" : "above 1e100"));
        return invalid("cost from " + std::to_string(i) + " to " + std::to_string(j) + " is " + what +
                       " (leave unreachable nodes out of the problem)");
      }
    }
  }
  if (p.time_limit_ms < 0) return invalid("time_limit_ms is negative");
  if (p.max_iterations < 0) return invalid("max_iterations is negative");
  size_t customers = 0;
  for (size_t i = 0; i < n; ++i) customers += is_depot[i] ? 0 : 1;
  if (p.nonempty_routes && customers < p.depots.size()) {
    return invalid("nonempty_routes needs at least one customer per vehicle: " + std::to_string(customers) +
                   " customers for " + std::to_string(p.depots.size()) + " vehicles");
  }
  return {};
}

}  // namespace muitare::routing
