// A compact copy of the traversability graph restricted to the nodes one search reached (the local
// planner's path region), so that the planner's repeated searches between its viewpoints run on a few
// thousand nodes that fit in cache instead of the whole sub-map's arrays (the legs were the local plan's
// tail: 7-13 ms of a 10-14 ms p99 call on the bench's 140 x 130 m deck).
//
// Searches on it give exactly what the same searches on the full graph with the region filter give: nodes
// keep their relative order (local ids ascend with global ids, so the heap breaks ties alike) and every
// node's edges keep their order. That holds for a set closed under the filtered edges (what one search from
// a node reached is); exact() says whether the set given was (else the caller searches the full graph).
#pragma once

#include <algorithm>
#include <vector>

#include "server/explore/graph/graph.hpp"

namespace muitare::explore {

class RegionGraph {
 public:
  // nodes: ids of g (any order, no duplicates); allowed: the filter the searches on g would use.
  template <class Allowed>
  void build(const Graph& g, std::vector<int> nodes, Allowed allowed) {
    clear();
    std::sort(nodes.begin(), nodes.end());
    global_of_ = std::move(nodes);
    if (local_of_.size() < static_cast<size_t>(g.size())) local_of_.resize(g.size(), -1);
    for (size_t i = 0; i < global_of_.size(); ++i) local_of_[global_of_[i]] = static_cast<int>(i);
    exact_ = true;
    graph_.pos.clear();
    graph_.offsets.assign(1, 0);
    graph_.targets.clear();
    graph_.costs.clear();
    for (int u : global_of_) {
      graph_.pos.push_back(g.pos[u]);
      for (int e = g.offsets[u]; e < g.offsets[u + 1]; ++e) {
        const int v = g.targets[e];
        if (v < 0) continue;
        if (local_of_[v] >= 0) {
          graph_.targets.push_back(local_of_[v]);
          graph_.costs.push_back(g.costs[e]);
        } else if (allowed(v)) {
          exact_ = false;  // reachable from u within the region, yet not in the set: not closed
        }
      }
      graph_.offsets.push_back(static_cast<int>(graph_.targets.size()));
    }
  }
  // Forget the region (keeps the storage).
  void clear() {
    for (int u : global_of_) local_of_[u] = -1;
    global_of_.clear();
  }
  bool exact() const { return exact_; }
  const Graph& graph() const { return graph_; }
  int local(int global) const {
    return global >= 0 && static_cast<size_t>(global) < local_of_.size() ? local_of_[global] : -1;
  }
  int global(int local) const { return global_of_[local]; }

 private:
  Graph graph_;
  std::vector<int> global_of_;  // local id -> id in the full graph (ascending)
  std::vector<int> local_of_;   // id in the full graph -> local id, -1 outside the region
  bool exact_ = true;
};

}  // namespace muitare::explore
