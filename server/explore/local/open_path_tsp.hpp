// A small open-path TSP for the local planner: from node 0 through every other node, optionally ending at
// the last node (where the local path joins the global path). Nearest neighbour, then 2-opt and or-opt
// until no move improves. Sizes are a dozen nodes, so O(n^3) per pass is nothing.
#pragma once

#include <vector>

namespace muitare::explore {

// cost: n*n row-major, symmetric or not. Returns the visiting order, starting with 0 (and ending with n-1
// when fixed_end).
std::vector<int> solve_open_path(const std::vector<double>& cost, int n, bool fixed_end);
double path_cost(const std::vector<double>& cost, int n, const std::vector<int>& order);

}  // namespace muitare::explore
