// Exact min-max solution for small problems: Held-Karp path costs per depot and subset, then a subset
// partition dynamic program over the vehicles (O(K 3^c) for c customers).
#pragma once

#include <vector>

#include "server/routing/route_set.hpp"

namespace muitare::routing {

constexpr int kExactMaxCustomers = 10;

// Fills `routes` (customers per vehicle) with a min-max optimal assignment. Returns false when the
// problem has more than kExactMaxCustomers customers or has no feasible solution (nonempty routes
// with fewer customers than vehicles).
bool solve_exact(CostView cost, const std::vector<int>& depots, const std::vector<int>& customers, bool closed,
                 bool nonempty_routes, std::vector<std::vector<int>>& routes);

}  // namespace muitare::routing
