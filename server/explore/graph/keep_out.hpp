// Temporary keep-out zones for one plan: a teammate's body, or the stretch ahead of where an agent gave its
// path up (PathEvent kBlocked), as extra cost on the edges that enter the graph's nodes there. Costs, not
// removed edges: what lies behind a teammate stays reachable (a removed edge would make the local planner
// find it unseeable and exhaust its cell for good, and the global planner abandon it after 30 s), only the
// way through it costs so much that any way round within that length is taken.
//
// ScopedEdgeCosts changes the plan's own copy of a graph and puts every cost back when it ends, so one copy
// serves each agent's plan in turn.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <utility>
#include <vector>

#include "server/explore/graph/graph.hpp"
#include "server/explore/graph/nav_graph.hpp"

namespace muitare::explore {

// A vertical cylinder around centre (in the graph's frame): ground nodes horizontally within radius_m and
// within [centre.z - below_m, centre.z + above_m].
struct KeepOutDisc {
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  float radius_m = 1.0f;
  float below_m = 1.0f;
  float above_m = 1.0f;
  bool contains(const Eigen::Vector3f& p) const {
    const float dz = p.z() - centre.z();
    return dz >= -below_m && dz <= above_m && (p - centre).head<2>().squaredNorm() <= radius_m * radius_m;
  }
};

class ScopedEdgeCosts {
 public:
  explicit ScopedEdgeCosts(Graph& graph) : graph_(graph) {}
  ~ScopedEdgeCosts() { undo(); }
  ScopedEdgeCosts(const ScopedEdgeCosts&) = delete;
  ScopedEdgeCosts& operator=(const ScopedEdgeCosts&) = delete;

  // Adds penalty_m to every edge of the graph that enters node (any source). Returns the edges changed.
  int penalize_node(int node, float penalty_m);
  // Adds penalty_m to every edge that enters a node of nav (the graph this was made for) inside the disc for
  // which keep(node) holds. Only the columns the disc covers (and their edges' reach) are looked at. Returns
  // the nodes penalized.
  template <class Keep>
  int penalize_disc(const NavGraph& nav, const KeepOutDisc& disc, float penalty_m, Keep keep);

  // Puts every cost back (also done at the end of the scope).
  void undo();
  size_t changed_edges() const { return saved_.size(); }

 private:
  void add(int edge, float penalty_m) {
    saved_.emplace_back(edge, graph_.costs[edge]);
    graph_.costs[edge] += penalty_m;
  }
  // The nodes of nav in the columns [cx0, cx1] x [cy0, cy1].
  template <class Visit>
  static void for_nodes_in_columns(const NavGraph& nav, int cx0, int cx1, int cy0, int cy1, Visit visit);
  static bool column_range(const NavGraph& nav, const KeepOutDisc& disc, int margin, int* cx0, int* cx1, int* cy0,
                           int* cy1);

  Graph& graph_;
  std::vector<std::pair<int, float>> saved_;  // (edge, cost before), undone in reverse order
  std::vector<int> inside_;                   // scratch: nodes of the current disc (sorted)
};

// Whether the segment a-b passes horizontally within the disc (its height band judged at the closest point),
// the disc's radius taken inset_m smaller. On a 0.5 m grid the nodes nearest a disc's edge lie on its rim
// (contains() counts the rim as inside) and a step between two nodes just outside dips in by its chord's
// sagitta (3-7 cm at a 1 m radius): a way that keeps the rim's distance is "through" at inset_m = 0 (session 8,
// loop/3 mtare: the only way past a parked teammate ran 1.00 m beside it, was refused at every plan, and the
// agent waited for good). The planner judges its ways round a teammate with an inset of 0.1 m.
bool segment_enters(const KeepOutDisc& disc, const Eigen::Vector3f& a, const Eigen::Vector3f& b, float inset_m = 0.0f);

template <class Visit>
void ScopedEdgeCosts::for_nodes_in_columns(const NavGraph& nav, int cx0, int cx1, int cy0, int cy1, Visit visit) {
  for (int cx = cx0; cx <= cx1; ++cx)
    for (int cy = cy0; cy <= cy1; ++cy) {
      const NavGraph::Levels* l = nav.levels.find(cx, cy);
      if (l == nullptr) continue;
      for (int k = 0; k < l->count; ++k) visit(l->first + k);
    }
}

template <class Keep>
int ScopedEdgeCosts::penalize_disc(const NavGraph& nav, const KeepOutDisc& disc, float penalty_m, Keep keep) {
  int cx0, cx1, cy0, cy1;
  if (&nav.graph != &graph_ || !(penalty_m > 0) || !column_range(nav, disc, 0, &cx0, &cx1, &cy0, &cy1)) return 0;
  inside_.clear();
  for_nodes_in_columns(nav, cx0, cx1, cy0, cy1, [&](int v) {
    if (v < graph_.size() && (nav.alive.empty() || nav.alive[v]) && disc.contains(graph_.pos[v]) && keep(v))
      inside_.push_back(v);
  });
  if (inside_.empty()) return 0;
  std::sort(inside_.begin(), inside_.end());
  // Sources of edges into the disc: the disc's columns and those an edge (bridges included) reaches from.
  constexpr int kEdgeReachColumns = 3;
  column_range(nav, disc, kEdgeReachColumns, &cx0, &cx1, &cy0, &cy1);
  for_nodes_in_columns(nav, cx0, cx1, cy0, cy1, [&](int u) {
    if (u >= graph_.size()) return;
    for (int e = graph_.offsets[u]; e < graph_.offsets[u + 1]; ++e) {
      const int v = graph_.targets[e];
      if (v >= 0 && std::binary_search(inside_.begin(), inside_.end(), v)) add(e, penalty_m);
    }
  });
  return static_cast<int>(inside_.size());
}

}  // namespace muitare::explore
