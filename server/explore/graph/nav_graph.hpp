// The traversability graph: one node per traversable ground level of a column (multi-level), edges to the
// 8 neighbouring columns when the height change respects the step and slope limits and the target's ground
// is not steeper than max_slope_deg (per column the step limit alone would pass slopes up to
// atan(max_step / column), 35 degrees at 0.35 m / 0.5 m) (diagonals only when
// both orthogonal columns are traversable too, so paths do not squeeze between two corners), and across
// one never-observed column (lidar ring gaps on the ground) when the column beyond matches.
// build_nav_graph() builds it from scratch; IncrementalNavGraph (incremental_nav_graph.hpp) keeps one up
// to date between plans and gives the same graph (tested).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "server/explore/graph/graph.hpp"
#include "server/explore/world/tiled_grid.hpp"
#include "server/explore/world/world_model.hpp"

namespace muitare::explore {

struct NavGraph {
  // Edge slots per node, one per neighbouring direction: node u's edges are [kSlots u, kSlots (u + 1)) of
  // graph.targets / graph.costs, an unused slot has target -1 (so a node's edges change in place).
  static constexpr int kSlots = 8;
  Graph graph;
  std::vector<int> ix, iy;          // column of each node
  std::vector<char> frontier;       // the ground level is a frontier
  std::vector<char> near_obstacle;  // a neighbouring column has an obstacle in the clearance band
  std::vector<char> steep;          // the ground's slope here exceeds max_slope_deg (not entered)
  std::vector<char> tight;          // the robot's footprint does not fit here (robot_radius_m; not entered)
  // 0: a freed node id (its column changed its levels): no edges, never found or reached. Ids are stable
  // between incremental updates, so freed ones stay until a compaction renumbers the graph.
  std::vector<char> alive;
  struct Levels {
    int first = -1;  // id of the column's lowest level; its levels are consecutive ids, sorted by height
    int count = 0;
  };
  TiledGrid<Levels> levels;
  double res = 1;
  int live = 0;  // alive nodes

  int live_nodes() const { return live; }
  // The node under p (ground in [p.z - below, p.z + above]) in p's column or, failing that, the nearest such
  // node within radius_cells columns. -1 if none.
  int find_node(const Eigen::Vector3d& p, double below, double above, int radius_cells) const;
  // The level of column (ix, iy) closest in height to z within max_dz (ties: the higher), -1 if none.
  int level_near(int ix, int iy, float z, float max_dz) const;
};

// The edge rule's limits, from the config (max_step_m, max_slope_deg, obstacle_penalty_m, clearance_m).
struct NavEdgeRule {
  explicit NavEdgeRule(const ExploreConfig& cfg);
  double res;
  float step, slope_tan, penalty, clear;
  bool limit_surface_slope;
  int max_gap;  // never-observed columns bridged in a row (ring gaps)
  // Column offsets whose data an edge of a node reads (3 x 3 and the bridge lines): a change in a column
  // changes the edges of the nodes in the columns at these offsets from it (the set is symmetric).
  std::vector<std::pair<int, int>> reach;
};

// Where a ground level's node stands: its column's centre moved by the footprint offset, at the level's height.
Eigen::Vector3f node_position(int cx, int cy, const WorldModel::GroundLevel& g, double res);

// Recomputes whether node u's ground is steeper than the slope limit (central differences of the heights of
// its neighbouring columns' levels). Returns whether that changed.
bool compute_steepness(NavGraph& nav, const NavEdgeRule& rule, int u);

// Recomputes the kSlots edges of node u from the nodes of its neighbouring columns (levels, heights,
// near_obstacle) and, for bridges, the world's observations. Returns whether any slot changed.
bool compute_node_edges(NavGraph& nav, const WorldModel& world, const NavEdgeRule& rule, int u);

NavGraph build_nav_graph(const WorldModel& world);

// The roadmap for global planning: one node per connected patch of the traversability graph inside a block
// of block_cells x block_cells columns (so floors and ramps stay separate nodes), placed at the patch's
// member nearest its centroid (ties: the smallest (x, y, z), so the choice does not depend on node ids); an
// edge wherever a traversability edge joins two patches, costing the distance between the two.
// A patch is joined by edges that go both ways (has_edge both ways, below): the traversability graph has one-way
// edges (into a steep or too-tight node, a step judged against the slope on one side, a bridge judged from
// one side), and a patch joined through one would give the global planner routes through it that no path
// on the traversability graph follows (session 8, loop/3 mtare: an agent sent back and forth for 200 s).
// So every member of a patch reaches every other, and a roadmap route is a traversability path.
struct Roadmap {
  Graph graph;
  std::vector<int> fine_rep;      // roadmap node -> representative traversability node (-1: a freed node)
  std::vector<int> node_of_fine;  // traversability node -> roadmap node (-1: a freed traversability node)
};

Roadmap build_roadmap(const NavGraph& nav, int block_cells);

// Whether the graph has an edge v -> u (the way back of an edge u -> v).
inline bool has_edge(const Graph& g, int v, int u) {
  for (int e = g.offsets[v]; e < g.offsets[v + 1]; ++e)
    if (g.targets[e] == u) return true;
  return false;
}

// Whether fine node a is a better patch representative than b at squared distances da, db to the centroid.
bool better_representative(const NavGraph& nav, int a, double da, int b, double db);

}  // namespace muitare::explore
