// TARE's local planner for one agent: in the local horizon around it, candidate viewpoints on reachable
// ground, what each sees of the uncovered surface and the ground frontiers (range, vertical field of view,
// occlusion), a randomized repeated greedy set cover, and a shortest open path through the chosen viewpoints
// that ends where the agent's global path leaves the horizon.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "server/explore/graph/nav_graph.hpp"
#include "server/explore/local/region_graph.hpp"
#include "server/explore/progress/visit_ledger.hpp"
#include "server/explore/world/world_model.hpp"

namespace muitare::explore {

struct LocalPlanRequest {
  int agent_node = -1;                     // traversability node under the agent
  std::vector<int> global_path_nodes;      // the agent's global path as traversability nodes (may be empty)
  // Index in global_path_nodes of the first routed cell's anchor (-1: none). The local path hands over to
  // the global path there at the latest: past it, a route that doubles back (a corridor: the anchor ahead,
  // the next cell behind) made the local path skip the anchor and turn (docs/explore.md, cause 1).
  int global_first_anchor_index = -1;
  uint64_t seed = 1;
  // The first viewpoint of the agent's previous local path: kept as the next one while it still sees enough,
  // so that replanning does not make the agent turn back and forth between near-equal tours.
  bool has_committed = false;
  // The committed viewpoint still has targets to resolve (its scan has not come): keep it even when what it
  // sees left the horizon, while it is reachable; without this the agent turned at the horizon's edge, where
  // targets come and go with each metre it moves, back and forth for minutes (rooms/1).
  bool keep_committed = false;
  // Session-4 rule (CompletionRule::kCellExhaustion): the agent's own position is candidate 0, what it sees
  // yet is uncovered is given up, and cells wholly in the horizon with nothing coverable are exhausted.
  bool judge_from_pose = true;
  // Cooperative mode: only targets in these cells count for this agent (the cells the routing gave it and
  // the cells nobody was given); nullptr: every target in the horizon.
  const std::vector<uint64_t>* allowed_cells = nullptr;  // sorted
  Eigen::Vector3f committed = Eigen::Vector3f::Zero();
};

struct LocalPlan {
  std::vector<int> path_nodes;   // traversability nodes from the agent on (empty: nothing to do locally)
  int global_resume_index = -1;  // the global path continues from global_path_nodes[index] (-1: not at all)
  int viewpoints = 0;            // viewpoints on the path
  int first_viewpoint = -1;      // traversability node of the first one (-1: none)
  int candidates = 0;            // candidate viewpoints evaluated
  int targets = 0;               // uncovered surface voxels and frontiers in the horizon
  int coverable = 0;             // targets some candidate sees
  int covered_weight = 0;        // weight the chosen viewpoints see
  std::vector<uint64_t> exhausted_cells;  // judge_from_pose: cells inside the horizon with nothing coverable left
  // judge_from_pose: targets the agent's own position sees by the model yet are uncovered: to give up.
  std::vector<uint32_t> give_up_voxels;
  std::vector<uint64_t> give_up_frontiers;
  std::vector<uint32_t> coverable_voxels; // surface voxel ids some worthwhile candidate sees (sorted)
  std::vector<uint64_t> coverable_cells;  // cells holding a target some worthwhile candidate sees (sorted)
  std::vector<uint64_t> coverable_frontiers;  // frontier keys some worthwhile candidate sees (sorted)
  Eigen::Vector3f horizon_lo = Eigen::Vector3f::Zero(), horizon_hi = Eigen::Vector3f::Zero();  // the horizon box
  // The chosen viewpoints (path order) and the targets each was chosen for (weighted targets it sees): the
  // completion rule counts an attempt at them once the agent's scan from there is in the map.
  struct Viewpoint {
    int node = -1;
    std::vector<TargetRef> targets;
  };
  std::vector<Viewpoint> chosen;
  // Targets in the horizon that no candidate viewpoint on the reachable ground sees (worth a visit), with
  // their cells: given up once an agent visited the cell's anchor (nothing reachable here can resolve them).
  struct Unseeable {
    uint64_t cell = 0;
    TargetRef target;
  };
  std::vector<Unseeable> unseeable;
};

class LocalPlanner {
 public:
  explicit LocalPlanner(const ExploreConfig& config) : config_(config) {}
  LocalPlan plan(const WorldModel& world, const NavGraph& nav, const LocalPlanRequest& request);

 private:
  ExploreConfig config_;
  DijkstraSearch search_;
  DijkstraSearch leg_search_;
  RegionGraph region_;  // the path region's compact graph for the searches between viewpoints
};

}  // namespace muitare::explore
