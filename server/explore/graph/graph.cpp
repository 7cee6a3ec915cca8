#include "server/explore/graph/graph.hpp"

#include <algorithm>

namespace muitare::explore {

// Only the nodes the last search touched are cleared; a grown graph (the nav graph between plans) only
// appends fresh entries, so repeated searches cost what they visit, not the graph's size.
void DijkstraSearch::reset(int n) {
  for (int v : touched_) {
    if (v < static_cast<int>(dist_.size())) {
      dist_[v] = kInfCost;
      parent_[v] = -1;
    }
  }
  touched_.clear();
  dist_.resize(n, kInfCost);
  parent_.resize(n, -1);
  is_target_.resize(n, 0);
}

std::vector<int> DijkstraSearch::path_to(int node) const {
  std::vector<int> path;
  if (node < 0 || node >= static_cast<int>(dist_.size()) || dist_[node] == kInfCost) return path;
  for (int v = node; v >= 0; v = parent_[v]) path.push_back(v);
  std::reverse(path.begin(), path.end());
  return path;
}

std::vector<int> astar(const Graph& g, int source, int goal, float* length) {
  if (length) *length = kInfCost;
  const int n = g.size();
  if (source < 0 || source >= n || goal < 0 || goal >= n) return {};
  std::vector<float> dist(n, kInfCost);
  std::vector<int> parent(n, -1);
  std::vector<char> closed(n, 0);
  using Item = std::pair<float, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  const Eigen::Vector3f goal_pos = g.pos[goal];
  auto h = [&](int v) { return (g.pos[v] - goal_pos).norm(); };
  dist[source] = 0;
  open.push({h(source), source});
  while (!open.empty()) {
    const int u = open.top().second;
    open.pop();
    if (closed[u]) continue;
    closed[u] = 1;
    if (u == goal) break;
    for (int e = g.offsets[u]; e < g.offsets[u + 1]; ++e) {
      const int v = g.targets[e];
      if (v < 0) continue;
      const float nd = dist[u] + g.costs[e];
      if (nd < dist[v]) {
        dist[v] = nd;
        parent[v] = u;
        open.push({nd + h(v), v});
      }
    }
  }
  if (dist[goal] == kInfCost) return {};
  if (length) *length = dist[goal];
  std::vector<int> path;
  for (int v = goal; v >= 0; v = parent[v]) path.push_back(v);
  std::reverse(path.begin(), path.end());
  return path;
}

}  // namespace muitare::explore
