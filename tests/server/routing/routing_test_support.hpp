// Test helpers: seeded instance generators, an independent route-cost evaluator and a brute-force
// min-max solver (assignment enumeration x permutation enumeration) to compare the solver against.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "server/routing/mdvrp.hpp"

namespace muitare::routing::testing {

inline Problem euclidean_problem(int num_nodes, std::vector<int> depots, bool closed, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> coord(0.0, 100.0);
  std::vector<double> x(num_nodes), y(num_nodes);
  for (int i = 0; i < num_nodes; ++i) {
    x[i] = coord(rng);
    y[i] = coord(rng);
  }
  Problem p;
  p.num_nodes = num_nodes;
  p.cost.resize(static_cast<size_t>(num_nodes) * num_nodes);
  for (int i = 0; i < num_nodes; ++i) {
    for (int j = 0; j < num_nodes; ++j) p.cost[i * num_nodes + j] = std::hypot(x[i] - x[j], y[i] - y[j]);
  }
  p.depots = std::move(depots);
  p.closed_tours = closed;
  p.seed = seed;
  return p;
}

// Asymmetric costs: Euclidean plus a random one-way surcharge (like uphill ramps), so c(i,j) != c(j,i).
inline Problem asymmetric_problem(int num_nodes, std::vector<int> depots, bool closed, uint64_t seed) {
  Problem p = euclidean_problem(num_nodes, std::move(depots), closed, seed);
  std::mt19937_64 rng(seed * 7919 + 1);
  std::uniform_real_distribution<double> extra(0.0, 60.0);
  for (double& c : p.cost) c += extra(rng);
  for (int i = 0; i < num_nodes; ++i) p.cost[i * num_nodes + i] = 0.0;
  return p;
}

inline double route_cost(const Problem& p, int vehicle, const std::vector<int>& route) {
  const int n = p.num_nodes;
  double c = 0.0;
  int at = p.depots[vehicle];
  for (int u : route) {
    c += p.cost[at * n + u];
    at = u;
  }
  if (p.closed_tours && !route.empty()) c += p.cost[at * n + p.depots[vehicle]];
  return c;
}

inline double minmax_of(const Problem& p, const std::vector<std::vector<int>>& routes) {
  double m = 0.0;
  for (size_t v = 0; v < routes.size(); ++v) m = std::max(m, route_cost(p, static_cast<int>(v), routes[v]));
  return m;
}

inline std::vector<int> customers_of(const Problem& p) {
  std::vector<int> out;
  for (int i = 0; i < p.num_nodes; ++i) {
    if (std::find(p.depots.begin(), p.depots.end(), i) == p.depots.end()) out.push_back(i);
  }
  return out;
}

// Brute force: every assignment of customers to vehicles, every order per vehicle.
inline double brute_force_minmax(const Problem& p) {
  const std::vector<int> cust = customers_of(p);
  const int c = static_cast<int>(cust.size());
  const int k = static_cast<int>(p.depots.size());
  // best[v][subset]: cheapest order of that subset for vehicle v, by trying every permutation.
  std::vector<std::vector<double>> best(k, std::vector<double>(1u << c, 0.0));
  for (int v = 0; v < k; ++v) {
    for (unsigned s = 1; s < (1u << c); ++s) {
      std::vector<int> members;
      for (int i = 0; i < c; ++i) {
        if (s & (1u << i)) members.push_back(cust[i]);
      }
      std::sort(members.begin(), members.end());
      double b = std::numeric_limits<double>::infinity();
      do {
        b = std::min(b, route_cost(p, v, members));
      } while (std::next_permutation(members.begin(), members.end()));
      best[v][s] = b;
    }
  }
  double answer = std::numeric_limits<double>::infinity();
  std::vector<int> assign(c, 0);
  while (true) {
    std::vector<unsigned> subset(k, 0);
    for (int i = 0; i < c; ++i) subset[assign[i]] |= 1u << i;
    double m = 0.0;
    bool empty_route = false;
    for (int v = 0; v < k; ++v) {
      m = std::max(m, best[v][subset[v]]);
      empty_route = empty_route || subset[v] == 0;
    }
    if (!(p.nonempty_routes && empty_route)) answer = std::min(answer, m);
    int i = 0;
    while (i < c && ++assign[i] == k) assign[i++] = 0;
    if (i == c) break;
  }
  return answer;
}

}  // namespace muitare::routing::testing
