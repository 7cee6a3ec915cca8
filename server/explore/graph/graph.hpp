// A directed weighted graph in compressed rows (CSR) with node positions, and the shortest-path searches on
// it: Dijkstra (bounded, with a filter on the nodes it may expand) and A* (Euclidean heuristic, admissible
// because every edge costs at least the distance between its end points).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <functional>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

namespace muitare::explore {

struct Graph {
  std::vector<Eigen::Vector3f> pos;  // node positions in M
  std::vector<int> offsets{0};       // edges of node i: [offsets[i], offsets[i+1])
  std::vector<int> targets;          // < 0: an unused edge slot (the nav graph keeps 8 slots per node)
  std::vector<float> costs;          // >= Euclidean length of the edge
  int size() const { return static_cast<int>(pos.size()); }
};

constexpr float kInfCost = std::numeric_limits<float>::infinity();

// Reusable Dijkstra state: arrays of the graph's size, reset only where touched (cheap repeated searches).
class DijkstraSearch {
 public:
  // Search from source. Only nodes for which allowed(node) holds are reached; costs above max_cost stop it.
  // If targets is non-empty the search ends once all of them are settled.
  template <class Allowed>
  void run(const Graph& g, int source, Allowed allowed, float max_cost = kInfCost,
           const std::vector<int>& targets = {});
  void run_all(const Graph& g, int source) { run(g, source, [](int) { return true; }); }

  float dist(int node) const { return node >= 0 && node < static_cast<int>(dist_.size()) ? dist_[node] : kInfCost; }
  int parent(int node) const { return parent_[node]; }
  const std::vector<int>& reached() const { return touched_; }  // settled or labelled nodes
  // Node ids from the source to node (empty when unreached).
  std::vector<int> path_to(int node) const;

 private:
  using Item = std::pair<float, int>;
  void reset(int n);
  void label(int v, float d, int p) {
    if (dist_[v] == kInfCost) touched_.push_back(v);
    dist_[v] = d;
    parent_[v] = p;
  }
  std::vector<float> dist_;
  std::vector<int> parent_;
  std::vector<int> touched_;
  std::vector<char> is_target_;
  std::vector<Item> heap_;  // the open list (a binary min-heap), kept to reuse its storage
};

// A* from source to goal; returns the node ids (empty if unreachable) and the length.
std::vector<int> astar(const Graph& g, int source, int goal, float* length = nullptr);

template <class Allowed>
void DijkstraSearch::run(const Graph& g, int source, Allowed allowed, float max_cost,
                         const std::vector<int>& targets) {
  reset(g.size());
  if (source < 0 || source >= g.size()) return;
  int remaining = 0;
  for (int t : targets) {
    if (t >= 0 && t < g.size() && !is_target_[t]) {
      is_target_[t] = 1;
      ++remaining;
    }
  }
  const bool stop_on_targets = remaining > 0;
  const auto later = std::greater<Item>();
  heap_.clear();
  label(source, 0.f, -1);
  heap_.push_back({0.f, source});
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), later);
    const auto [d, u] = heap_.back();
    heap_.pop_back();
    if (d > dist_[u]) continue;
    if (is_target_[u]) {
      is_target_[u] = 0;
      if (stop_on_targets && --remaining == 0) break;
    }
    for (int e = g.offsets[u]; e < g.offsets[u + 1]; ++e) {
      const int v = g.targets[e];
      if (v < 0) continue;
      const float nd = d + g.costs[e];
      if (nd >= dist_[v] || nd > max_cost || !allowed(v)) continue;
      label(v, nd, u);
      heap_.push_back({nd, v});
      std::push_heap(heap_.begin(), heap_.end(), later);
    }
  }
  for (int t : targets) {
    if (t >= 0 && t < g.size()) is_target_[t] = 0;
  }
}

}  // namespace muitare::explore
