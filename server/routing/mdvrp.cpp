#include "server/routing/mdvrp.hpp"

#include <chrono>
#include <cmath>
#include <limits>

namespace muitare::routing {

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
  const auto t0 = std::chrono::steady_clock::now();
  Solution s;
  const int n = p.num_nodes;
  if (p.depots.empty()) { s.status = SolveStatus::kNoVehicles; s.message = "no vehicles"; return s; }
  if (n <= 0 || p.cost.size() != static_cast<size_t>(n) * n) { s.message = "cost size mismatch"; return s; }
  std::vector<char> is_depot(n, 0);
  for (int d : p.depots) {
    if (d < 0 || d >= n) { s.message = "depot out of range"; return s; }
    is_depot[d] = 1;
  }
  for (double c : p.cost) if (!std::isfinite(c) || c < 0) { s.message = "bad cost"; return s; }
  const int k = static_cast<int>(p.depots.size());
  s.routes.assign(k, {});
  std::vector<int> last(p.depots);
  std::vector<double> len(k, 0.0);
  // Greedy: repeatedly give the nearest remaining customer to the currently shortest route.
  std::vector<char> done(n, 0);
  int remaining = 0;
  for (int i = 0; i < n; ++i) if (!is_depot[i]) ++remaining;
  while (remaining > 0) {
    int v = 0;
    for (int r = 1; r < k; ++r) if (len[r] < len[v]) v = r;
    int best = -1;
    double bc = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
      if (is_depot[i] || done[i]) continue;
      const double c = p.cost[static_cast<size_t>(last[v]) * n + i];
      if (c < bc) { bc = c; best = i; }
    }
    done[best] = 1; --remaining;
    s.routes[v].push_back(best);
    len[v] += bc; last[v] = best;
  }
  for (int r = 0; r < k; ++r) {
    if (p.closed_tours) len[r] += p.cost[static_cast<size_t>(last[r]) * n + p.depots[r]];
    s.total_cost += len[r];
    s.minmax_cost = std::max(s.minmax_cost, len[r]);
  }
  s.status = SolveStatus::kFeasible;
  s.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace muitare::routing
