// The traversability graph: one node per traversable ground level of a column (multi-level), edges to the
// 8 neighbouring columns when the height change respects the step and slope limits (diagonals only when
// both orthogonal columns are traversable too, so paths do not squeeze between two corners), and across
// one never-observed column (lidar ring gaps on the ground) when the column beyond matches.
// Rebuilt from the world model before each plan (O(ground columns)).
#pragma once

#include <Eigen/Core>
#include <unordered_map>
#include <vector>

#include "server/explore/graph/graph.hpp"
#include "server/explore/world/world_model.hpp"

namespace muitare::explore {

struct NavGraph {
  Graph graph;
  std::vector<int> ix, iy;          // column of each node
  std::vector<char> frontier;       // the ground level is a frontier
  std::unordered_map<uint64_t, int> first_node;  // column key -> id of its lowest level; levels are consecutive
  std::unordered_map<uint64_t, int> level_count;
  double res = 1;

  // The node under p (ground in [p.z - below, p.z + above]) in p's column or, failing that, the nearest such
  // node within radius_cells columns. -1 if none.
  int find_node(const Eigen::Vector3d& p, double below, double above, int radius_cells) const;
};

NavGraph build_nav_graph(const WorldModel& world);

// The roadmap for global planning: one node per connected patch of the traversability graph inside a block
// of block_cells x block_cells columns (so floors and ramps stay separate nodes), placed at the patch's
// member nearest its centroid; an edge wherever a traversability edge joins two patches.
struct Roadmap {
  Graph graph;
  std::vector<int> fine_rep;      // roadmap node -> representative traversability node
  std::vector<int> node_of_fine;  // traversability node -> roadmap node
};

Roadmap build_roadmap(const NavGraph& nav, int block_cells);

}  // namespace muitare::explore
