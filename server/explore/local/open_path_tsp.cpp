#include "server/explore/local/open_path_tsp.hpp"

#include <algorithm>

namespace muitare::explore {

double path_cost(const std::vector<double>& cost, int n, const std::vector<int>& order) {
  double c = 0;
  for (size_t i = 1; i < order.size(); ++i) c += cost[order[i - 1] * n + order[i]];
  return c;
}

std::vector<int> solve_open_path(const std::vector<double>& cost, int n, bool fixed_end) {
  if (n <= 0) return {};
  if (n == 1) return {0};
  const int last_free = fixed_end ? n - 2 : n - 1;  // nodes 1..last_free are free to order
  std::vector<int> order{0};
  std::vector<char> used(n, 0);
  used[0] = 1;
  if (fixed_end) used[n - 1] = 1;
  for (int step = 1; step <= last_free; ++step) {
    const int u = order.back();
    int best = -1;
    for (int v = 1; v <= last_free; ++v) {
      if (!used[v] && (best < 0 || cost[u * n + v] < cost[u * n + best])) best = v;
    }
    used[best] = 1;
    order.push_back(best);
  }
  if (fixed_end) order.push_back(n - 1);
  // Movable positions: 1 .. hi (the start and a fixed end stay).
  const int hi = static_cast<int>(order.size()) - (fixed_end ? 2 : 1);
  double current = path_cost(cost, n, order);
  for (int pass = 0; pass < 50; ++pass) {
    bool improved = false;
    for (int i = 1; i < hi; ++i) {  // 2-opt: reverse order[i..j]
      for (int j = i + 1; j <= hi; ++j) {
        std::reverse(order.begin() + i, order.begin() + j + 1);
        const double c = path_cost(cost, n, order);
        if (c + 1e-9 < current) {
          current = c;
          improved = true;
        } else {
          std::reverse(order.begin() + i, order.begin() + j + 1);
        }
      }
    }
    for (int i = 1; i <= hi; ++i) {  // or-opt: move one node elsewhere
      for (int j = 1; j <= hi; ++j) {
        if (i == j) continue;
        std::vector<int> cand = order;
        const int v = cand[i];
        cand.erase(cand.begin() + i);
        cand.insert(cand.begin() + j, v);
        const double c = path_cost(cost, n, cand);
        if (c + 1e-9 < current) {
          current = c;
          order.swap(cand);
          improved = true;
        }
      }
    }
    if (!improved) break;
  }
  return order;
}

}  // namespace muitare::explore
