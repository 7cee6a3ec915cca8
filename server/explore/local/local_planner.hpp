// TARE's local planner for one agent: in the local horizon around it, candidate viewpoints on reachable
// ground, what each sees of the uncovered surface and the ground frontiers (range, vertical field of view,
// occlusion), a randomized repeated greedy set cover, and a shortest open path through the chosen viewpoints
// that ends where the agent's global path leaves the horizon.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "server/explore/graph/nav_graph.hpp"
#include "server/explore/world/world_model.hpp"

namespace muitare::explore {

struct LocalPlanRequest {
  int agent_node = -1;                     // traversability node under the agent
  std::vector<int> global_path_nodes;      // the agent's global path as traversability nodes (may be empty)
  uint64_t seed = 1;
  // The first viewpoint of the agent's previous local path: kept as the next one while it still sees enough,
  // so that replanning does not make the agent turn back and forth between near-equal tours.
  bool has_committed = false;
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
  std::vector<uint64_t> exhausted_cells;  // cells inside the horizon with nothing coverable left
  std::vector<uint32_t> coverable_voxels; // surface voxel ids some worthwhile candidate sees (sorted)
  std::vector<uint64_t> coverable_cells;  // cells holding a target some worthwhile candidate sees (sorted)
  // Targets the agent's own position sees by the model yet are uncovered: to give up (WorldModel::give_up_*).
  std::vector<uint32_t> give_up_voxels;
  std::vector<uint64_t> give_up_frontiers;
};

class LocalPlanner {
 public:
  explicit LocalPlanner(const ExploreConfig& config) : config_(config) {}
  LocalPlan plan(const WorldModel& world, const NavGraph& nav, const LocalPlanRequest& request);

 private:
  ExploreConfig config_;
  DijkstraSearch search_;
  DijkstraSearch leg_search_;
};

}  // namespace muitare::explore
