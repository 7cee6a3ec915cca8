// Every parameter of the exploration planner, with its default and its meaning, in one place.
// Lengths in metres, angles in degrees, times in seconds unless the name says otherwise. All of them are
// expressed in the sub-map frame M (z up), the frame the planner works in.
#pragma once

#include <cstdint>

namespace muitare::explore {

// How targets and cells are judged done (docs/explore.md).
enum class CompletionRule {
  // Session 4 (the default): what the agent's current pose sees is given up; a cell wholly in a local horizon
  // with nothing coverable, or a far cell whose approach node the agent's pose reached with nothing coverable,
  // is exhausted as a whole.
  kCellExhaustion,
  // Session 5 (experimental, not yet better in the sweep): targets given up only after target_attempts scans
  // from viewpoints chosen for them (progress/visit_ledger.hpp), cells never exhausted as a whole; given-up
  // frontiers leave their cell; the local path hands over at the first anchor; see docs/explore.md.
  kTargetVisits,
};

// What the agents do once no exploring cell is left.
enum class CompletionBehaviour {
  kReturnToStart,  // plan a path back to the first pose each agent was given, then report done
  kStop,           // stay where they are (empty path) and report done
};

struct ExploreConfig {
  // --- World model -------------------------------------------------------------------------------------
  double voxel_size_m = 1.0;       // surface voxels (coverage) and the occlusion grid, edge
  // Ground columns (traversability), xy edge. Finer than the surface voxels: with 1 m columns a 0.2 m wall
  // on a column boundary blocks two rows of columns and a 1.8 m door often keeps no free column.
  double column_size_m = 0.5;
  double ground_bin_m = 0.2;       // vertical resolution of the per-column height bins
  double max_point_range_m = 40;   // scan points farther than this from the sensor are ignored (sparse, noisy)
  double min_point_range_m = 0.5;  // closer ones too (the robot's own body)
  // kTargetVisits: points from farther than this make surface and "observed" but do not close the free
  // space above a surface seen from nearer (their position suffers the keyframe's yaw error times the
  // range; see WorldModel::recompute_ground). The session-4 rule ignores it (measured worse with it).
  double obstacle_range_m = 12;
  // A point in the clearance band above a column's floor that this many later scans did not hit again, while
  // each of them hit that floor, was not there: it no longer closes the free space (0: every point stays).
  // Keyframe poses drift (odometry), so a wall seen again and again from places further on is smeared over
  // 1.5-2 m and closes the doors the robot came through; a scan that hits the floor of a column also hits
  // what stands on it there (the rings above, same azimuth), so a real obstacle is hit again by such scans
  // and a misplaced one is not (see WorldModel::recompute_ground, docs/explore.md session 10). Off by default
  // for now: at 3 the oracle sweep goes from 19 to 23 of 30, but the oracle test's rooms/2 mui-tare then
  // takes 123 s against mtare's 102 s (at 5: rooms/2 stuck at 88 %).
  int stale_obstacle_scans = 0;
  double sensor_height_m = 1.0;    // lidar above the ground it stands on; the ground under a scan is z_S - this
  // The lidar cannot see the ground close around itself (a VLP-16 at 1 m sees it from about 3.7 m on); the
  // ground under the sensor, in a disc of this radius, is taken as observed (a column that shows an obstacle
  // above it still is not traversable).
  double footprint_fill_radius_m = 3.0;

  // Turn the planner's grid about z to the dominant wall direction of the first scan (1 m columns then
  // keep 1.8 m doors open in walls at any angle to M; see world/grid_alignment.hpp).
  bool align_grid_to_walls = true;

  // --- Traversability (ground robot, multi-level) --------------------------------------------------------
  double max_step_m = 0.35;           // height change allowed between neighbouring ground columns
  double max_slope_deg = 25;          // ... or this slope, whichever is larger over the column distance
  double clearance_m = 1.2;           // free height needed above a ground surface (no points in it)
  double ground_tolerance_m = 0.15;   // points this close above a surface belong to it (rough ground)
  double obstacle_penalty_m = 0.5;    // extra cost entering a column next to an obstacle (keeps off walls)
  // Robot footprint: ground whose nearest obstacle (in the clearance band, from the points' extents in the
  // neighbouring columns) is closer than this is not entered; a node moves within its column, away from
  // obstacles, to get this clearance (so doors of about 2 x radius + a margin stay open). 0: no footprint
  // (the default for now; 0.3 fits the simulator's 0.6 m wide robot, see limit_surface_slope).
  double robot_radius_m = 0.0;
  // Do not enter ground whose surface slope (central differences over the neighbouring columns) exceeds
  // max_slope_deg: per column the step limit alone passes slopes up to atan(max_step_m / column_size_m)
  // (35 degrees at the defaults). Off by default for now: it and robot_radius_m change the planners'
  // trajectories, and with them on some oracle runs end early (docs/explore.md).
  bool limit_surface_slope = false;

  // --- Coverage (what a viewpoint sees) ------------------------------------------------------------------
  double coverage_range_m = 12;         // a surface point counts as covered once seen from at most this far
  double vertical_fov_half_deg = 15;    // lidar vertical half field of view (VLP-16: +-15)
  double frontier_view_range_m = 6;     // a viewpoint this close (with line of sight) resolves a ground frontier
  int frontier_weight = 4;              // a frontier counts as this many surface points in the set cover

  // --- Global subspace grid (TARE cells) -----------------------------------------------------------------
  double cell_size_xy_m = 10;
  double cell_size_z_m = 5;
  int cell_min_uncovered = 8;   // a cell with at least this many uncovered surface voxels is exploring
  int cell_min_frontiers = 2;   // ... or at least this many ground frontiers
  // An exploring cell no agent can reach at all (no reachable roadmap node anywhere) for this long is
  // abandoned: explored from then on, counted in PlanResult::cells_abandoned_unreachable. Until then it
  // blocks completion (agents wait), so completion never hides a cell that was merely cut off for a moment.
  double cell_unreachable_abandon_s = 30;

  // --- Local planner -------------------------------------------------------------------------------------
  double local_horizon_half_xy_m = 15;  // local horizon: a box of 30 m x 30 m around the agent ...
  double local_horizon_half_z_m = 4;    // ... and +-4 m in height (one floor of the garage)
  // Paths to the horizon's viewpoints may leave the horizon by this much (a ramp that starts outside it).
  double local_path_margin_m = 10;
  double viewpoint_spacing_m = 2;       // candidate viewpoints on a grid of this spacing on reachable ground
  int min_viewpoint_gain = 3;           // stop adding viewpoints whose marginal gain is below this (weighted)
  int greedy_repetitions = 8;           // randomized greedy set cover, best of this many (TARE)
  int greedy_top_k = 3;                 // each greedy step picks at random among the k best gains
  int max_viewpoints = 12;              // at most this many viewpoints per local path

  // --- Roadmap and global planner ------------------------------------------------------------------------
  double roadmap_block_m = 6;         // roadmap nodes: one per connected ground patch of 6 m x 6 m
  double cell_anchor_radius_m = 8;    // a cell without reachable ground is reached via a roadmap node this close
  int global_time_limit_ms = 5;       // routing solver time limit per call
  int global_max_iterations = 0;      // > 0: the solver also stops after this many iterations (reproducible)
  uint64_t seed = 1;                  // all randomness (set cover, routing) derives from this

  // --- Replanning and completion -------------------------------------------------------------------------
  // kTargetVisits (progress/visit_ledger.hpp, docs/explore.md "session 5"): a target is given up only
  // after it was tried, i.e. target_attempts scans taken within visit_tolerance_m of viewpoints chosen to
  // resolve it left it unresolved; an agent standing at such a point that long without a scan counts as
  // there (a standing robot sends no keyframe).
  CompletionRule completion_rule = CompletionRule::kCellExhaustion;
  int target_attempts = 2;
  double visit_tolerance_m = 1.5;
  double scan_wait_s = 4.0;
  // Targets that no viewpoint on the reachable ground sees: given up in a cell once an agent visited its
  // anchor (those in that agent's horizon), the rest of a visited cell after every agent was idle of better
  // work (no viewpoint for anyone) this long.
  double idle_give_up_s = 10.0;
  double replan_period_s = 1.0;  // the caller should call plan() this often, and on events (merge, path end)
  CompletionBehaviour on_complete = CompletionBehaviour::kReturnToStart;
  double arrival_radius_m = 1.5;  // within this of its start an agent that returns is done

  // --- Teammates and blocked stretches as temporary obstacles (graph/keep_out.hpp) ------------------------
  // Each agent's plan treats the other agents of its sub-map as obstacles: the traversability edges into
  // ground within teammate_keep_out_m of a teammate (and nearer to it than to the planned agent, so an agent
  // can always move away from a teammate beside it) cost teammate_node_penalty_m more each (crossing a
  // teammate costs about 4 of them), parked_teammate_node_penalty_m for a parked teammate (its last plan
  // gave it nothing to do: it will not move out of the way), whose roadmap node can also cost
  // parked_teammate_roadmap_penalty_m more to enter (0, off: at 1000 it made rooms/3 seed 5 oracle declare
  // completion at 11 s with 86 % explored, docs/explore.md). A path that still passes within
  // teammate_keep_out_m of a teammate is re-planned there round it, or, if there is no way round a parked
  // one, ends before it (the agent waits).
  bool teammates_as_obstacles = true;
  double teammate_keep_out_m = 1.0;
  double teammate_node_penalty_m = 10;
  double parked_teammate_node_penalty_m = 1000;
  double parked_teammate_roadmap_penalty_m = 0;
  // Where an agent gave its path up (PathEvent kBlocked, SubmapPlanner::report_blocked): discs of
  // blocked_radius_m every blocked_radius_m along its last path from blocked_start_m to blocked_ahead_m
  // ahead of its position cost blocked_node_penalty_m more per node entered, in that agent's plans only,
  // for blocked_memory_s.
  double blocked_start_m = 0.5;
  double blocked_ahead_m = 1.5;
  double blocked_radius_m = 0.5;
  double blocked_node_penalty_m = 10;
  double blocked_memory_s = 15;
};

}  // namespace muitare::explore
