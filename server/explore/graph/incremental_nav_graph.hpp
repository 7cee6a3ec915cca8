// Keeps the traversability graph and the roadmap of one world model up to date between plans. Rebuilding
// both from every column each plan cost 30-50 ms on a full-size map (a quarter of a garage run); here each
// update() recomputes only the nodes of the columns the world model changed (WorldModel::take_changed_columns),
// the edges that read them (NavEdgeRule::reach) and the roadmap blocks whose nodes or edges changed.
// The result equals build_nav_graph() / build_roadmap() of the same world up to node numbering (tested).
//
// Node ids are stable between updates: a column whose number of levels changes gets fresh ids and its old
// ones are freed (NavGraph::alive), reused by later columns of that many levels; when freed ids exceed a
// quarter of all, the graph is renumbered from scratch (ids change then, as they may at any update).
// Usage: one per WorldModel, for its whole life (it must see every change):
//   world.update(); nav.update(world); use nav.nav(), nav.roadmap() until the next update.
#pragma once

#include <vector>

#include "server/explore/explore_config.hpp"
#include "server/explore/graph/nav_graph.hpp"
#include "server/explore/world/flat_key_map.hpp"
#include "server/explore/world/world_model.hpp"

namespace muitare::explore {

// The graph renumbered as build_nav_graph() numbers it (columns by packed key, levels by height; freed ids
// dropped): the same arrays, id for id, as a build from scratch of the same world. The planners break ties
// by node id, so planning on this copy keeps their plans what they were while the edges (the costly part of
// a build) come from the incremental update. O(nodes) plus a sort of the columns.
NavGraph canonical_nav_graph(const NavGraph& nav);

class IncrementalNavGraph {
 public:
  // keep_roadmap false: the roadmap is not maintained (roadmap() stays empty), for a caller that builds it
  // from canonical_nav_graph() anyway (SubmapPlanner); saves its upkeep (3.4 % of a garage run's CPU).
  explicit IncrementalNavGraph(const ExploreConfig& config, bool keep_roadmap = true);

  void update(WorldModel& world);

  const NavGraph& nav() const { return nav_; }
  const Roadmap& roadmap() const { return roadmap_; }

  // What the last update() did (tests, benchmarks).
  struct Stats {
    bool full_rebuild = false;
    int changed_columns = 0;
    int edge_columns = 0;     // columns whose nodes' edges were recomputed
    int roadmap_blocks = 0;   // blocks whose patches were recomputed
  };
  const Stats& last_update() const { return stats_; }

 private:
  struct Block {
    int bx = 0, by = 0;
    std::vector<int> patches;  // its roadmap nodes
    uint32_t patch_stamp = 0, adjacency_stamp = 0;
  };
  void rebuild(const WorldModel& world);
  void update_columns(const WorldModel& world, const std::vector<WorldModel::ColumnIndex>& changed);
  void set_column_nodes(const WorldModel& world, int cx, int cy);
  int allocate_nodes(int count);
  void free_nodes(int first, int count);
  Block& block_of_column(int cx, int cy);
  void mark_block(int cx, int cy);
  void update_roadmap();
  void recompute_patches(Block& b);
  void recompute_adjacency(Block& b);
  template <class F>
  void for_each_block_node(const Block& b, F&& f) const;
  int allocate_patch();

  ExploreConfig config_;
  bool keep_roadmap_;
  NavEdgeRule rule_;
  int block_cells_;
  NavGraph nav_;
  Roadmap roadmap_;
  Stats stats_;
  std::vector<std::vector<int>> free_nodes_;  // by level count: first ids of freed runs
  int freed_ = 0;
  TiledGrid<uint32_t> edge_stamp_;  // pass that last recomputed a column's steepness or edges (dedupe)
  uint32_t column_stamp_ = 0;
  uint32_t stamp_ = 0;              // update count (roadmap block dedupe)
  // Roadmap state: blocks (by packed block key), their patches, each patch's neighbours.
  FlatKeyMap block_index_;
  std::vector<Block> blocks_;
  std::vector<int> dirty_blocks_;
  std::vector<std::vector<int>> patch_adjacency_;
  std::vector<int> free_patches_;
};

}  // namespace muitare::explore
