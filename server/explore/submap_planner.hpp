// The exploration planner of one sub-map (MUI-TARE Algorithm 3 for one m): a TARE-style hierarchy in the
// sub-map frame M. Keyframes grow the world model; plan() runs the global planner (roadmap distances, min-max
// routing over exploring cells) and one local planner per agent (viewpoints, set cover, TSP) and splices them.
//
// Usage (the server's main loop):
//   SubmapPlanner planner(config);
//   planner.add_scan(agent, T_M_S, keyframe.points_S);      // per keyframe; on a merge, build a new planner
//   planner.set_agent_pose(agent, T_M_A);                     // latest odometry, mapped into M
//   PlanResult r = planner.plan(now_s, agents, PlanMode::kCooperative);   // about 1 Hz and on events
//
// Not thread-safe; no I/O; deterministic for a given input sequence and config seed (up to the routing
// solver's time limit).
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <memory>
#include <span>

#include "server/explore/explore_config.hpp"
#include "server/explore/plan_result.hpp"
#include "server/explore/progress/visit_ledger.hpp"

namespace muitare::explore {

class WorldModel;
class IncrementalNavGraph;
struct NavGraph;
struct Roadmap;

class SubmapPlanner {
 public:
  explicit SubmapPlanner(const ExploreConfig& config = {});
  ~SubmapPlanner();
  SubmapPlanner(SubmapPlanner&&) noexcept;
  SubmapPlanner& operator=(SubmapPlanner&&) noexcept;

  // Grow the world model from one scan: points in the sensor frame S, T_M_S places S in M. Points that are
  // not finite or out of range are dropped (counted in scan_points_dropped()). Cheap: no planning here.
  void add_scan(AgentId agent, const Eigen::Isometry3d& T_M_S, std::span<const Eigen::Vector3f> points_S);

  // Latest pose of agent body A in M. The first pose given is the agent's start (kReturnToStart).
  void set_agent_pose(AgentId agent, const Eigen::Isometry3d& T_M_A);
  void set_agent_position(AgentId agent, const Eigen::Vector3d& p_M);
  void forget_agent(AgentId agent);

  // The agent gave its path up at position_M (PathEvent kBlocked: its safety layer could not get along it).
  // The stretch of its last planned path from ExploreConfig::blocked_start_m to blocked_ahead_m ahead of
  // position_M costs more in its own plans for blocked_memory_s from now_s (graph/keep_out.hpp). Returns
  // false (and records nothing) when there is no last path of that agent near position_M to take it from.
  bool report_blocked(AgentId agent, const Eigen::Vector3d& position_M, double now_s);

  // Plan for the listed agents (the agents of this sub-map). now_s is the caller's clock.
  PlanResult plan(double now_s, std::span<const AgentId> agents, PlanMode mode);

  // True when replan_period_s has passed since the last plan() (the caller also replans on events).
  bool replan_due(double now_s) const;

  // A* on the traversability graph between the ground points nearest to two positions in M.
  PathResult plan_path(const Eigen::Vector3d& from_M, const Eigen::Vector3d& to_M);

  // Status of the subspace cell containing p_M (for displays and tests).
  enum class CellStatus { kUnexplored, kExploring, kExplored };
  CellStatus cell_status(const Eigen::Vector3d& p_M);

  size_t surface_voxels() const;
  size_t covered_surface_voxels() const;
  size_t scan_points_dropped() const;
  // Teammates as obstacles, summed over plans: paths re-planned round a teammate, paths that ended short of
  // a parked teammate, and blocked stretches recorded / in force in the last plan.
  struct KeepOutCounters {
    uint64_t paths_rerouted_round_teammate = 0;
    uint64_t paths_held_for_teammate = 0;
    uint64_t blocked_stretches = 0;
    uint64_t blocked_without_path = 0;
    int blocked_in_force = 0;
  };
  const KeepOutCounters& keep_out_counters() const { return keep_out_; }
  const ExploreConfig& config() const { return config_; }

 private:
  struct AgentState {
    bool has_pose = false;
    Eigen::Vector3d position_M = Eigen::Vector3d::Zero();  // in G (see to_G)
    Eigen::Vector3d start_M = Eigen::Vector3d::Zero();     // in G
    bool returned = false;
    bool has_committed = false;                       // its next viewpoint, kept across replans
    Eigen::Vector3f committed = Eigen::Vector3f::Zero();
    std::vector<Eigen::Vector3f> last_path;  // in G: the last path planned for it (blocked stretches come from it)
    bool parked = false;                     // its last plan gave it nothing to explore (waiting, done, returning)
    struct Blocked {
      std::vector<Eigen::Vector3f> centres;  // in G
      Eigen::Vector3f where = Eigen::Vector3f::Zero();  // where it gave up, in G
      double until_s = 0;
    };
    std::vector<Blocked> blocked;
  };
  // The planner works in a grid frame G: M turned about z so that the walls of the first scan run along
  // the grid axes (world/grid_alignment.hpp). Everything inside is in G; the interface speaks M.
  Eigen::Vector3d to_G(const Eigen::Vector3d& p_M) const { return R_G_M_ * p_M; }
  Eigen::Vector3d to_M(const Eigen::Vector3d& p_G) const { return R_G_M_.transpose() * p_G; }

  ExploreConfig config_;
  bool grid_fixed_ = false;
  Eigen::Matrix3d R_G_M_ = Eigen::Matrix3d::Identity();
  std::unique_ptr<WorldModel> world_;
  std::unique_ptr<IncrementalNavGraph> nav_;  // kept up to date with world_ (only what changed per plan)
  std::map<AgentId, AgentState> agents_;
  double last_plan_s_ = -1e300;
  uint64_t plan_count_ = 0;
  std::map<AgentId, std::vector<uint64_t>> last_routes_;  // previous cells per agent, warm start
  std::map<uint64_t, double> unreachable_since_;          // exploring cells no agent reaches: since when (now_s)
  struct CellVerdicts {                                   // see PlanResult::cells_exhausted_in_horizon etc.
    int exhausted_in_horizon = 0, exhausted_at_approach = 0, abandoned_unreachable = 0, voxels_above_reach = 0;
    int given_up_tried = 0, given_up_unseeable = 0, given_up_idle = 0, visits_by_scan = 0, visits_standing = 0;
  };
  CellVerdicts verdicts_;
  VisitLedger ledger_;
  double idle_since_s_ = -1;  // every agent without a viewpoint since (-1: someone has one)
  bool resolved(const TargetRef& t) const;
  // Gives up targets; returns how many were not resolved before. *cells_explored: cells that stopped exploring.
  int give_up(const std::vector<TargetRef>& targets, int* cells_explored);
  // Per plan: gives up surface the lidar can never cover from the ground the agents reach near it.
  void give_up_above_reach(const NavGraph& nav, const Roadmap& roadmap, std::span<const int> agent_nodes);
  size_t dropped_points_ = 0;
  KeepOutCounters keep_out_;
};

}  // namespace muitare::explore
