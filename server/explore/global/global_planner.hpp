// The global planner of MUI-TARE (Algorithm 3, eq. 4): the exploring cells outside the agents' local
// horizons, each anchored at a reachable roadmap node; the distance matrix D' between agents and cells by
// Dijkstra on the roadmap; then min-max multi-depot routing (cooperative) or one single-agent open TSP per
// agent (independent, mTARE; TARE when there is one agent).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "server/explore/graph/nav_graph.hpp"
#include "server/explore/plan_result.hpp"
#include "server/explore/world/world_model.hpp"

namespace muitare::explore {

struct GlobalPlanRequest {
  std::vector<int> agent_nodes;               // traversability node per agent (all valid)
  PlanMode mode = PlanMode::kCooperative;
  uint64_t seed = 1;
  std::vector<std::vector<uint64_t>> warm_start;  // previous cell keys per agent (optional, same order)
  // Route also the cells inside a local horizon (the default, both modes). false (TARE's split): cells inside
  // a horizon are left to the local planner; a cell there whose targets the local planner cannot see from the
  // ground it reaches (a room behind a wall, its door beyond the path region) is then never led into, which
  // made mTARE declare completion at 53-90 % in rooms/loop.
  bool route_cells_in_horizon = true;
  // Cells settled at their anchor (an agent visited it, and the anchor has not moved since): not routed again,
  // left to the local planners and, once every agent is idle, to the completion rule (SubmapPlanner).
  std::function<bool(uint64_t cell, const Eigen::Vector3f& anchor)> settled;
};

struct GlobalPlan {
  std::vector<std::vector<uint64_t>> cells;   // per agent: cell keys in visiting order
  std::vector<std::vector<int>> path_nodes;   // per agent: traversability nodes (roadmap representatives),
                                              // from the agent through its cells' anchors
  std::vector<double> cost;                   // per agent: roadmap length of its route
  std::vector<std::vector<int>> anchor_nodes; // per agent: each routed cell's anchor (traversability node), as cells
  std::vector<int> first_anchor_index;        // per agent: index in path_nodes of its first cell's anchor (-1: none)
  int routed_cells = 0;       // exploring cells handed to the routing
  std::vector<uint64_t> unassigned_cells;  // exploring cells not given to any agent (sorted)
  int local_cells = 0;        // exploring cells left to the local planners (inside a horizon)
  int unreachable_cells = 0;  // exploring cells no agent can reach (no reachable roadmap node at all)
  int settled_cells = 0;      // exploring cells not routed because they are settled (GlobalPlanRequest::settled)
  // Exploring cells not routed because only frontiers keep them exploring and those cannot be resolved: on
  // ground no agent reaches, raised more than clearance_m above the reachable ground near it (roofs,
  // canopies, ceilings seen from below). They stay exploring in the counts but do not block completion.
  int beyond_reach_cells = 0;
  std::vector<uint64_t> unreachable_cell_keys;  // those cells (sorted)
  // Routed cells without reachable ground in or beside them, approached at the nearest reachable node
  // (far_anchor_nodes, traversability node ids, same order).
  std::vector<uint64_t> far_cells;
  std::vector<int> far_anchor_nodes;
  std::string message;
};

class GlobalPlanner {
 public:
  explicit GlobalPlanner(const ExploreConfig& config) : config_(config) {}
  GlobalPlan plan(const WorldModel& world, const NavGraph& nav, const Roadmap& roadmap,
                  const GlobalPlanRequest& request);

 private:
  ExploreConfig config_;
};

// The status a cell has from its counts (TARE): no data -> unexplored; uncovered surface or frontiers above
// the thresholds -> exploring; otherwise (or exhausted) explored.
enum class CellState { kUnexplored, kExploring, kExplored };
CellState cell_state(const WorldModel::CellCounts& counts, const ExploreConfig& config);

}  // namespace muitare::explore
