// Exact min-max solution for small problems: Held-Karp path costs per depot and subset, then a subset
// partition dynamic program over the vehicles (O(K 3^c) for c customers).
#pragma once

#include <vector>

#include "server/routing/route_set.hpp"

namespace muitare::routing {

constexpr int kExactMaxCustomers = 10;
// Bound on K * 3^c, the partition DP's inner steps: 2.5e5 is about 2 ms here (K = 3 at 10 customers,
// K = 10 at 9), so the exact path stays inside a global planner's budget.
constexpr double kExactMaxWork = 2.5e5;

// Fills `routes` (customers per vehicle) with a min-max optimal assignment. Returns false when the
// problem has more than kExactMaxCustomers customers, needs more than kExactMaxWork DP steps, or has no
// feasible solution (nonempty routes with fewer customers than vehicles).
bool solve_exact(CostView cost, const std::vector<int>& depots, const std::vector<int>& customers, bool closed,
                 bool nonempty_routes, std::vector<std::vector<int>>& routes);

}  // namespace muitare::routing
