// What a planning call returns: a path per agent in the sub-map frame M, a status per agent and the timing.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "server/mapping/keyframe.hpp"

namespace muitare::explore {

using AgentId = server::AgentId;

// How the global planner treats the agents of one sub-map.
enum class PlanMode {
  kCooperative,  // MUI-TARE: min-max multi-depot routing assigns the exploring cells to the agents (eq. 4)
  kIndependent,  // mTARE: each agent routes alone over all exploring cells (TARE is the N = 1 case)
};

enum class AgentStatus {
  kExploring,                   // following a path that covers something
  kWaiting,                     // nothing assigned to it right now while others still explore (path empty)
  kReturning,                   // exploration complete, heading back to its start
  kDone,                        // exploration complete and (if asked) back at its start; path empty
  kNoTraversableNeighbourhood,  // no traversable ground under or near its pose; path empty (stay)
  kNoPose,                      // plan() was asked about an agent whose pose was never set; path empty
  kInvalidPose,                 // its pose holds NaN or infinity; path empty
};

const char* to_string(AgentStatus status);
const char* to_string(PlanMode mode);

struct AgentPlan {
  AgentId agent = 0;
  AgentStatus status = AgentStatus::kNoPose;
  // Waypoints in M, starting at the agent's ground position: the local path (about 1 m spacing, through the
  // chosen viewpoints) followed by the coarse global path (roadmap nodes, a few metres apart).
  std::vector<Eigen::Vector3d> path_M;
  size_t local_waypoints = 0;   // path_M[0 .. local_waypoints) is the local part
  int viewpoints = 0;           // viewpoints the local path visits
  int assigned_cells = 0;       // exploring cells the global planner gave this agent
  double global_cost_m = 0;     // roadmap length of its global route
  double local_ms = 0;          // time of this agent's local plan
};

struct PlanResult {
  std::vector<AgentPlan> agents;  // one per agent asked about, same order
  bool exploration_complete = false;
  double world_ms = 0;    // map update, traversability graph and roadmap
  double global_ms = 0;   // distance matrix (Dijkstra on the roadmap) and routing
  double local_ms = 0;    // all agents' local plans together
  int cells_unexplored = 0, cells_exploring = 0, cells_explored = 0;
  int cells_unreachable = 0;  // exploring cells no agent of the sub-map can reach now (not yet abandoned)
  // Why cells stopped exploring without being covered, counted since the planner was made (each cell once):
  // kCellExhaustion: an agent reached ground in it and nothing there was coverable / no ground near it, an
  // agent stood at its approach node, nothing coverable. kTargetVisits: explored after target_attempts tries
  // of its targets / when its leftovers were given up with every agent idle.
  int cells_exhausted_in_horizon = 0;
  int cells_exhausted_at_approach = 0;
  int cells_abandoned_unreachable = 0;   // unreachable for cell_unreachable_abandon_s
  int voxels_above_reach = 0;            // uncovered surface voxels higher than the lidar can ever cover from the
                                         // ground near them (range and vertical FOV), given up
  // kTargetVisits: the completion rule's verdicts on targets (uncovered surface voxels and ground frontiers), since the
  // planner was made: given up after target_attempts scans from viewpoints chosen for them; seen by no
  // reachable viewpoint when an agent visited their cell's anchor; left in a visited cell with every agent
  // idle for idle_give_up_s. Visits judged by a scan taken there / by standing there (no scan came).
  int targets_given_up_tried = 0, targets_given_up_unseeable = 0, targets_given_up_idle = 0;
  int visits_by_scan = 0, visits_standing = 0;
  int visits_pending = 0;     // now: points agents stand at that wait for their scan (completion waits)
  std::string message;        // a reason when something was degraded (empty map, no agent, ...)
};

// A path between two points on the traversability graph (A*).
struct PathResult {
  bool found = false;
  std::string message;               // why not, when not found
  std::vector<Eigen::Vector3d> path_M;  // ground points in M, from start to goal
  double length_m = 0;
};

}  // namespace muitare::explore
