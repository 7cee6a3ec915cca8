#include "server/explore/global/global_planner.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "server/routing/mdvrp.hpp"

namespace muitare::explore {

CellState cell_state(const WorldModel::CellCounts& c, const ExploreConfig& cfg) {
  if (c.surface == 0 && c.frontiers == 0) return CellState::kUnexplored;
  if (c.exhausted) return CellState::kExplored;
  if (c.uncovered >= cfg.cell_min_uncovered || c.frontiers >= cfg.cell_min_frontiers) return CellState::kExploring;
  return CellState::kExplored;
}

namespace {
constexpr double kUnreachableCost = 1e6;  // finite: the solver rejects infinities; never chosen when avoidable
// Hysteresis: the previous routes stay unless the new solution's longest route is clearly shorter; without
// it near-equal solutions alternate between replans and the agents turn back and forth.
constexpr double kKeepPreviousFactor = 1.15;
constexpr double kKeepPreviousSlackM = 5.0;
// A metre of height difference counts as this many horizontal metres when a cell is approached from afar.
constexpr double kFarAnchorHeightWeight = 3.0;

// Per cell, the ground frontiers an agent could still resolve, and whether the cell has reachable ground
// near it to judge the others by (see beyond_reach).
struct FrontiersInReach {
  std::unordered_map<uint64_t, int> resolvable;  // cell -> frontiers on reachable ground or within reach of it
  std::unordered_map<uint64_t, int> judged;      // cell -> frontiers judged (reachable ground near the cell)
};

// A ground frontier is resolved when the columns next to it are observed at its height. The world model
// records hits only (no ray casting), and beyond the rim of ground raised above the floor (a roof, a tree's
// canopy, a ceiling seen from below) there is only air, so such a frontier is resolved only by standing on
// that ground, never from below. While no agent reaches it, and it lies more than clearance_m above every
// reachable ground near it (so it is no floor that merely is not joined yet: a corridor's floor beyond the
// lidar's ring gap stays routed), it is not worth routing to; the way up, if there is one (a ramp), is
// reachable ground with frontiers of its own. campus-patch: canopies and roofs at 1.4-8 m kept about 35 cells
// exploring for ever with 100 % of the volume seen. Reachable ground near a frontier: the highest reachable
// roadmap node in the cell columns within ceil(coverage_range / cell size) cells.
FrontiersInReach frontiers_in_reach(const WorldModel& world, const NavGraph& nav, const Roadmap& rm,
                                    const std::vector<char>& reachable, const ExploreConfig& cfg) {
  FrontiersInReach out;
  const double raised = cfg.clearance_m;
  const int n = std::max(1, static_cast<int>(std::ceil(cfg.coverage_range_m / cfg.cell_size_xy_m)));
  std::unordered_map<uint64_t, float> top;  // highest reachable ground per cell column (cx, cy, 0)
  for (int r = 0; r < rm.graph.size(); ++r) {
    if (!reachable[r]) continue;
    const Eigen::Vector3f p = rm.graph.pos[r];
    const Index3 ci = world.cell_index(p.cast<double>());
    auto [it, inserted] = top.try_emplace(pack_key({ci.x, ci.y, 0}), p.z());
    if (!inserted) it->second = std::max(it->second, p.z());
  }
  for (int v = 0; v < nav.graph.size(); ++v) {
    if (!nav.frontier[v]) continue;
    const Eigen::Vector3f p = nav.graph.pos[v];
    const uint64_t cell = world.cell_key(p.cast<double>());
    const int r = v < static_cast<int>(rm.node_of_fine.size()) ? rm.node_of_fine[v] : -1;
    if (r >= 0 && reachable[r]) {
      ++out.resolvable[cell];
      continue;
    }
    const Index3 ci = unpack_key(cell);
    float ground = -1e30f;
    bool any = false;
    for (int dx = -n; dx <= n; ++dx)
      for (int dy = -n; dy <= n; ++dy)
        if (auto it = top.find(pack_key({ci.x + dx, ci.y + dy, 0})); it != top.end()) {
          any = true;
          ground = std::max(ground, it->second);
        }
    if (!any) continue;  // no reachable ground near it: nothing to judge by (counted neither way)
    ++out.judged[cell];
    if (p.z() <= ground + raised) ++out.resolvable[cell];
  }
  return out;
}

// An exploring cell that is exploring only for its frontiers, and whose frontiers no agent can resolve
// (some judged, fewer resolvable than the exploring threshold), is not routed (GlobalPlan::beyond_reach_cells).
bool beyond_reach(const WorldModel::CellCounts& counts, const FrontiersInReach& f, uint64_t cell,
                  const ExploreConfig& cfg) {
  if (counts.uncovered >= cfg.cell_min_uncovered) return false;
  const auto j = f.judged.find(cell);
  if (j == f.judged.end() || j->second == 0) return false;
  const auto r = f.resolvable.find(cell);
  return (r == f.resolvable.end() ? 0 : r->second) < cfg.cell_min_frontiers;
}
}

GlobalPlan GlobalPlanner::plan(const WorldModel& world, const NavGraph& nav, const Roadmap& rm,
                               const GlobalPlanRequest& req) {
  const ExploreConfig& cfg = config_;
  const int K = static_cast<int>(req.agent_nodes.size());
  GlobalPlan out;
  out.cells.resize(K);
  out.path_nodes.resize(K);
  out.cost.assign(K, 0.0);
  out.anchor_nodes.resize(K);
  out.first_anchor_index.assign(K, -1);
  if (K == 0) {
    out.message = "no agents";
    return out;
  }
  const Graph& road = rm.graph;
  // Roadmap node of each agent and what it reaches.
  std::vector<int> agent_road(K, -1);
  std::vector<char> reachable(road.size(), 0);
  DijkstraSearch search;
  for (int k = 0; k < K; ++k) {
    const int f = req.agent_nodes[k];
    if (f < 0 || f >= static_cast<int>(rm.node_of_fine.size())) continue;
    agent_road[k] = rm.node_of_fine[f];
    search.run_all(road, agent_road[k]);
    for (int v : search.reached()) reachable[v] = 1;
  }
  // Roadmap nodes per cell.
  std::unordered_map<uint64_t, std::vector<int>> nodes_in_cell;
  std::vector<int> reachable_nodes;
  for (int v = 0; v < road.size(); ++v) {
    if (!reachable[v]) continue;
    nodes_in_cell[world.cell_key(road.pos[v].cast<double>())].push_back(v);
    reachable_nodes.push_back(v);
  }
  // Exploring cells, in key order (deterministic), with their anchors.
  std::vector<uint64_t> keys;
  for (const auto& [key, counts] : world.cells()) {
    if (cell_state(counts, cfg) == CellState::kExploring) keys.push_back(key);
  }
  std::sort(keys.begin(), keys.end());
  const FrontiersInReach in_reach = frontiers_in_reach(world, nav, rm, reachable, cfg);
  std::vector<uint64_t> cells;
  std::vector<int> anchor;
  const double hxy = cfg.local_horizon_half_xy_m, hz = cfg.local_horizon_half_z_m;
  for (uint64_t key : keys) {
    const Index3 ci = unpack_key(key);
    const Eigen::Vector3d center = world.cell_center(ci);
    bool in_horizon = false;
    for (int k = 0; k < K && !in_horizon; ++k) {
      if (req.agent_nodes[k] < 0) continue;
      const Eigen::Vector3d a = nav.graph.pos[req.agent_nodes[k]].cast<double>();
      in_horizon = std::abs(center.x() - a.x()) <= hxy && std::abs(center.y() - a.y()) <= hxy &&
                   std::abs(center.z() - a.z()) <= hz + 0.5 * cfg.cell_size_z_m;
    }
    if (in_horizon && !req.route_cells_in_horizon) {
      ++out.local_cells;
      out.unassigned_cells.push_back(key);
      continue;
    }
    if (beyond_reach(world.cells().at(key), in_reach, key, cfg)) {
      ++out.beyond_reach_cells;
      out.unassigned_cells.push_back(key);
      continue;
    }
    int best = -1;
    double best_d = 1e300;
    auto consider = [&](const std::vector<int>& list, bool own_cell) {
      for (int v : list) {
        const Eigen::Vector3d p = road.pos[v].cast<double>();
        const double dxy = std::hypot(p.x() - center.x(), p.y() - center.y());
        if (!own_cell) {
          // The cell's layer and the one below it (layers follow the floors; the plain grid without floors).
          const double zlo = world.cell_bounds({ci.x, ci.y, ci.z - 1}).min.z(), zhi = world.cell_bounds(ci).max.z();
          if (dxy > cfg.cell_anchor_radius_m || p.z() < zlo || p.z() > zhi) continue;
        }
        const double d = dxy + (own_cell ? 0.0 : 1000.0);  // prefer ground inside the cell
        if (d < best_d) {
          best_d = d;
          best = v;
        }
      }
    };
    if (auto it = nodes_in_cell.find(key); it != nodes_in_cell.end()) consider(it->second, true);
    if (best < 0) {
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 0; ++dz) {
            if (dx == 0 && dy == 0 && dz == 0) continue;
            auto it = nodes_in_cell.find(pack_key({ci.x + dx, ci.y + dy, ci.z + dz}));
            if (it != nodes_in_cell.end()) consider(it->second, false);
          }
    }
    bool far = false;
    if (best < 0) {
      // No reachable ground in or beside the cell (yet): approach it at the reachable roadmap node nearest to
      // it (height weighted, so the same floor is preferred). The ground towards it is often only unobserved
      // (lidar rings far apart); ignoring such cells would declare completion with space unseen.
      double best_far = 1e300;
      for (int v : reachable_nodes) {
        const Eigen::Vector3d p = road.pos[v].cast<double>();
        const double dz = kFarAnchorHeightWeight * (p.z() - center.z());
        const double d2 = (p.head<2>() - center.head<2>()).squaredNorm() + dz * dz;
        if (d2 < best_far) {
          best_far = d2;
          best = v;
        }
      }
      far = best >= 0;
    }
    if (best < 0) {
      ++out.unreachable_cells;
      out.unreachable_cell_keys.push_back(key);
      out.unassigned_cells.push_back(key);
      continue;
    }
    if (req.settled && req.settled(key, nav.graph.pos[rm.fine_rep[best]])) {
      ++out.settled_cells;
      out.unassigned_cells.push_back(key);
      continue;
    }
    cells.push_back(key);
    anchor.push_back(best);
    if (far) {
      out.far_cells.push_back(key);
      out.far_anchor_nodes.push_back(rm.fine_rep[best]);
    }
  }
  const int C = static_cast<int>(cells.size());
  out.routed_cells = C;
  if (C == 0) return out;

  // D': Dijkstra on the roadmap from every agent and every cell anchor.
  const int n = K + C;
  std::vector<int> node(n);
  for (int k = 0; k < K; ++k) node[k] = agent_road[k];
  for (int c = 0; c < C; ++c) node[K + c] = anchor[c];
  std::vector<int> target_nodes(anchor.begin(), anchor.end());
  std::vector<double> D(static_cast<size_t>(n) * n, kUnreachableCost);
  std::vector<std::vector<int>> parents(n);
  for (int i = 0; i < n; ++i) {
    if (node[i] < 0) continue;
    search.run(road, node[i], [](int) { return true; }, kInfCost, target_nodes);
    parents[i].assign(road.size(), -1);
    for (int v : search.reached()) parents[i][v] = search.parent(v);
    for (int j = 0; j < n; ++j) {
      if (node[j] < 0) continue;
      const float d = search.dist(node[j]);
      if (d < kInfCost) D[static_cast<size_t>(i) * n + j] = d;
    }
    D[static_cast<size_t>(i) * n + i] = 0;
  }

  auto solve = [&](const std::vector<int>& members, const std::vector<int>& depots_local,
                   const std::vector<std::vector<int>>& warm) {
    routing::Problem p;
    p.num_nodes = static_cast<int>(members.size());
    p.cost.resize(members.size() * members.size());
    for (size_t i = 0; i < members.size(); ++i)
      for (size_t j = 0; j < members.size(); ++j)
        p.cost[i * members.size() + j] = D[static_cast<size_t>(members[i]) * n + members[j]];
    p.depots = depots_local;
    p.closed_tours = false;
    p.time_limit_ms = cfg.global_time_limit_ms;
    p.max_iterations = cfg.global_max_iterations;
    p.seed = req.seed;
    p.warm_start = warm;
    return routing::solve(p);
  };
  auto cell_index_of = [&](uint64_t key) {
    auto it = std::lower_bound(cells.begin(), cells.end(), key);
    return it != cells.end() && *it == key ? static_cast<int>(it - cells.begin()) : -1;
  };
  // Cost of an open route (node ids of D') from agent k's depot.
  auto route_cost = [&](int k, const std::vector<int>& route) {
    double c = 0;
    int from = k;
    for (int v : route) {
      c += D[static_cast<size_t>(from) * n + v];
      from = v;
    }
    return c;
  };
  // Cell routes per agent as indices into `cells`.
  std::vector<std::vector<int>> routes(K);
  if (req.mode == PlanMode::kCooperative) {
    std::vector<int> members(n), depots(K);
    for (int i = 0; i < n; ++i) members[i] = i;
    for (int k = 0; k < K; ++k) depots[k] = k;
    std::vector<std::vector<int>> warm;
    if (static_cast<int>(req.warm_start.size()) == K) {
      std::vector<char> used(C, 0);
      warm.resize(K);
      for (int k = 0; k < K; ++k)
        for (uint64_t key : req.warm_start[k]) {
          const int c = cell_index_of(key);
          if (c >= 0 && !used[c]) {
            used[c] = 1;
            warm[k].push_back(K + c);
          }
        }
      bool all = true;
      for (int c = 0; c < C; ++c) all = all && used[c];
      if (!all) warm.clear();  // a partial warm start is not a solution; let the solver construct
    }
    const routing::Solution s = solve(members, depots, warm);
    if (s.status != routing::SolveStatus::kOptimal && s.status != routing::SolveStatus::kFeasible) {
      out.message = std::string("routing: ") + routing::to_string(s.status) + " " + s.message;
    } else {
      std::vector<std::vector<int>> chosen = s.routes;
      if (!warm.empty()) {
        double warm_max = 0;
        for (int k = 0; k < K; ++k) warm_max = std::max(warm_max, route_cost(k, warm[k]));
        if (warm_max <= kKeepPreviousFactor * s.minmax_cost + kKeepPreviousSlackM) chosen = warm;
      }
      for (int k = 0; k < K && k < static_cast<int>(chosen.size()); ++k)
        for (int v : chosen[k])
          if (v >= K) routes[k].push_back(v - K);
    }
  } else {
    for (int k = 0; k < K; ++k) {
      if (agent_road[k] < 0) continue;
      std::vector<int> members{k};
      for (int c = 0; c < C; ++c)
        if (D[static_cast<size_t>(k) * n + K + c] < kUnreachableCost) members.push_back(K + c);
      if (members.size() == 1) continue;
      // The previous route of this agent, if it still holds exactly the cells it reaches.
      std::vector<int> warm;
      if (k < static_cast<int>(req.warm_start.size())) {
        for (uint64_t key : req.warm_start[k]) {
          const int c = cell_index_of(key);
          const auto it = std::find(members.begin() + 1, members.end(), K + c);
          if (c >= 0 && it != members.end() && std::find(warm.begin(), warm.end(), K + c) == warm.end())
            warm.push_back(K + c);
        }
        if (warm.size() + 1 != members.size()) warm.clear();
      }
      std::vector<std::vector<int>> warm_local;
      if (!warm.empty()) {
        warm_local.emplace_back();
        for (int v : warm) warm_local[0].push_back(static_cast<int>(std::find(members.begin(), members.end(), v) - members.begin()));
      }
      const routing::Solution s = solve(members, {0}, warm_local);
      if (s.status != routing::SolveStatus::kOptimal && s.status != routing::SolveStatus::kFeasible) {
        out.message = std::string("routing: ") + routing::to_string(s.status) + " " + s.message;
        continue;
      }
      if (!warm.empty() && route_cost(k, warm) <= kKeepPreviousFactor * s.minmax_cost + kKeepPreviousSlackM) {
        for (int v : warm) routes[k].push_back(v - K);
      } else if (!s.routes.empty()) {
        for (int v : s.routes[0]) routes[k].push_back(members[v] - K);
      }
    }
  }

  // Paths on the roadmap: agent -> anchors in order, expanded through the Dijkstra parents.
  for (int k = 0; k < K; ++k) {
    int from = k;
    std::vector<int>& path = out.path_nodes[k];
    if (agent_road[k] >= 0) path.push_back(rm.fine_rep[agent_road[k]]);
    for (int c : routes[k]) {
      const int to = K + c;
      if (D[static_cast<size_t>(from) * n + to] >= kUnreachableCost) break;  // never route through a wall
      out.cost[k] += D[static_cast<size_t>(from) * n + to];
      std::vector<int> leg;
      for (int v = node[to]; v >= 0 && v != node[from]; v = parents[from][v]) leg.push_back(v);
      std::reverse(leg.begin(), leg.end());
      for (int v : leg) path.push_back(rm.fine_rep[v]);
      if (path.empty()) path.push_back(rm.fine_rep[node[to]]);
      if (out.first_anchor_index[k] < 0) out.first_anchor_index[k] = static_cast<int>(path.size()) - 1;
      out.cells[k].push_back(cells[c]);
      out.anchor_nodes[k].push_back(rm.fine_rep[node[to]]);
      from = to;
    }
  }
  return out;
}

}  // namespace muitare::explore
