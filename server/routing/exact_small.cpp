#include "server/routing/exact_small.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace muitare::routing {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Best path from a depot through every subset of customers: cost and the order that achieves it.
struct SubsetPaths {
  std::vector<double> best;             // per subset
  std::vector<std::vector<int>> order;  // per subset: indices into customers
};

SubsetPaths held_karp(CostView c, int depot, const std::vector<int>& cust, bool closed) {
  const int m = static_cast<int>(cust.size());
  const int full = 1 << m;
  std::vector<double> p(static_cast<size_t>(full) * m, kInf);
  std::vector<int> parent(static_cast<size_t>(full) * m, -1);
  for (int j = 0; j < m; ++j) p[(1u << j) * m + j] = c(depot, cust[j]);
  for (int s = 1; s < full; ++s) {
    for (int j = 0; j < m; ++j) {
      if (!(s & (1 << j))) continue;
      const double here = p[static_cast<size_t>(s) * m + j];
      if (here == kInf) continue;
      for (int k = 0; k < m; ++k) {
        if (s & (1 << k)) continue;
        const int t = s | (1 << k);
        const double cand = here + c(cust[j], cust[k]);
        if (cand < p[static_cast<size_t>(t) * m + k]) {
          p[static_cast<size_t>(t) * m + k] = cand;
          parent[static_cast<size_t>(t) * m + k] = j;
        }
      }
    }
  }
  SubsetPaths out;
  out.best.assign(full, kInf);
  out.order.assign(full, {});
  out.best[0] = 0.0;
  for (int s = 1; s < full; ++s) {
    int end = -1;
    for (int j = 0; j < m; ++j) {
      if (!(s & (1 << j))) continue;
      const double v = p[static_cast<size_t>(s) * m + j] + (closed ? c(cust[j], depot) : 0.0);
      if (v < out.best[s]) {
        out.best[s] = v;
        end = j;
      }
    }
    std::vector<int> order;
    for (int t = s, j = end; j >= 0;) {
      order.push_back(j);
      const int pj = parent[static_cast<size_t>(t) * m + j];
      t &= ~(1 << j);
      j = pj;
    }
    std::reverse(order.begin(), order.end());
    out.order[s] = std::move(order);
  }
  return out;
}

}  // namespace

bool solve_exact(CostView cost, const std::vector<int>& depots, const std::vector<int>& customers, bool closed,
                 bool nonempty_routes, std::vector<std::vector<int>>& routes) {
  const int m = static_cast<int>(customers.size());
  const int k = static_cast<int>(depots.size());
  if (m > kExactMaxCustomers || k == 0) return false;
  if (nonempty_routes && k > m) return false;
  if (k * std::pow(3.0, m) > kExactMaxWork) return false;
  const int full = 1 << m;
  std::map<int, SubsetPaths> per_depot;
  for (int d : depots) {
    if (!per_depot.count(d)) per_depot.emplace(d, held_karp(cost, d, customers, closed));
  }
  // Per vehicle, its depot's subset costs (the empty subset costs nothing unless routes must be nonempty).
  std::vector<std::vector<double>> vehicle_cost(k);
  for (int v = 0; v < k; ++v) {
    vehicle_cost[v] = per_depot.at(depots[v]).best;
    if (nonempty_routes) vehicle_cost[v][0] = kInf;
  }
  auto path_cost = [&](int v, int subset) { return vehicle_cost[v][subset]; };
  // g[v][s]: best (max, then sum) over vehicles 0..v serving exactly subset s.
  std::vector<std::vector<double>> g(k, std::vector<double>(full, kInf));
  std::vector<std::vector<double>> sum(k, std::vector<double>(full, kInf));
  std::vector<std::vector<int>> choice(k, std::vector<int>(full, 0));
  for (int s = 0; s < full; ++s) {
    g[0][s] = path_cost(0, s);
    sum[0][s] = g[0][s];
    choice[0][s] = s;
  }
  for (int v = 1; v < k; ++v) {
    const double* mine_cost = vehicle_cost[v].data();
    const double* prev_max = g[v - 1].data();
    const double* prev_sum = sum[v - 1].data();
    for (int s = 0; s < full; ++s) {
      double best_max = kInf;
      double best_sum = kInf;
      int best_t = 0;
      for (int t = s;; t = (t - 1) & s) {  // every subset t of s, t = s down to 0
        const double mine = mine_cost[t];
        const double rest = prev_max[s ^ t];
        const double mx = std::max(mine, rest);
        if (mx < best_max || (mx == best_max && mx < kInf && prev_sum[s ^ t] + mine < best_sum)) {
          best_max = mx;
          best_sum = prev_sum[s ^ t] + mine;
          best_t = t;
        }
        if (t == 0) break;
      }
      g[v][s] = best_max;
      sum[v][s] = best_sum;
      choice[v][s] = best_t;
    }
  }
  if (g[k - 1][full - 1] == kInf) return false;
  routes.assign(k, {});
  for (int v = k - 1, s = full - 1; v >= 0; --v) {
    const int t = choice[v][s];
    for (int idx : per_depot.at(depots[v]).order[t]) routes[v].push_back(customers[idx]);
    s ^= t;
  }
  return true;
}

}  // namespace muitare::routing
