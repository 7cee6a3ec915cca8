#include "server/explore/graph/incremental_nav_graph.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace muitare::explore {

namespace {
int floor_div(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
// A compaction renumbers the graph once freed ids exceed this share of all (and this many).
constexpr int kCompactMinFreed = 4096;
constexpr int kCompactFreedShare = 4;  // 1/4
}  // namespace

IncrementalNavGraph::IncrementalNavGraph(const ExploreConfig& config, bool keep_roadmap)
    : config_(config),
      keep_roadmap_(keep_roadmap),
      rule_(config),
      block_cells_(std::max(1, static_cast<int>(std::lround(config.roadmap_block_m / config.column_size_m)))) {
  nav_.res = config.column_size_m;
}

void IncrementalNavGraph::update(WorldModel& world) {
  const std::vector<WorldModel::ColumnIndex> changed = world.take_changed_columns();
  stats_ = Stats{};
  stats_.changed_columns = static_cast<int>(changed.size());
  if (changed.empty()) return;
  ++stamp_;
  const bool compact = freed_ > std::max(kCompactMinFreed, nav_.graph.size() / kCompactFreedShare);
  // Most of the map changed (the first plan, a replay after a merge): one pass over it is cheaper.
  const bool most = 2 * changed.size() > world.column_count();
  if (compact || most || nav_.graph.size() == 0) {
    rebuild(world);
  } else {
    update_columns(world, changed);
  }
  if (keep_roadmap_) update_roadmap();
}

void IncrementalNavGraph::rebuild(const WorldModel& world) {
  stats_.full_rebuild = true;
  nav_ = build_nav_graph(world);
  free_nodes_.clear();
  freed_ = 0;
  roadmap_ = Roadmap{};
  block_index_ = FlatKeyMap{};
  blocks_.clear();
  dirty_blocks_.clear();
  patch_adjacency_.clear();
  free_patches_.clear();
  for (int u = 0; u < nav_.graph.size(); ++u) mark_block(nav_.ix[u], nav_.iy[u]);
}

void IncrementalNavGraph::update_columns(const WorldModel& world, const std::vector<WorldModel::ColumnIndex>& changed) {
  // 1. The nodes of the changed columns (all of them before any edge: edges read the neighbours' nodes).
  for (const WorldModel::ColumnIndex& c : changed) set_column_nodes(world, c.ix, c.iy);
  // 2. Steepness of the nodes next to a changed column (it reads the 4 neighbours), each column once.
  ++column_stamp_;
  for (const WorldModel::ColumnIndex& c : changed) {
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        if (dx != 0 && dy != 0) continue;
        const NavGraph::Levels* l = nav_.levels.find(c.ix + dx, c.iy + dy);
        if (l == nullptr || l->count == 0) continue;
        uint32_t& stamp = edge_stamp_.get(c.ix + dx, c.iy + dy);
        if (stamp == column_stamp_) continue;
        stamp = column_stamp_;
        for (int k = 0; k < l->count; ++k) compute_steepness(nav_, rule_, l->first + k);
      }
    }
  }
  // 3. The edges of every node that reads a changed column, each column once.
  ++column_stamp_;
  for (const WorldModel::ColumnIndex& c : changed) {
    for (const auto& [ox, oy] : rule_.reach) {
      const int cx = c.ix + ox, cy = c.iy + oy;
      const NavGraph::Levels* l = nav_.levels.find(cx, cy);
      if (l == nullptr || l->count == 0) continue;
      uint32_t& stamp = edge_stamp_.get(cx, cy);
      if (stamp == column_stamp_) continue;
      stamp = column_stamp_;
      ++stats_.edge_columns;
      bool connectivity = false;
      for (int k = 0; k < l->count; ++k) connectivity = compute_node_edges(nav_, world, rule_, l->first + k) || connectivity;
      if (connectivity) mark_block(cx, cy);
    }
  }
}

void IncrementalNavGraph::set_column_nodes(const WorldModel& world, int cx, int cy) {
  const WorldModel::Column* c = world.column(cx, cy);
  const int count = c == nullptr ? 0 : static_cast<int>(c->ground.size());
  if (count == 0 && nav_.levels.find(cx, cy) == nullptr) return;
  NavGraph::Levels& l = nav_.levels.get(cx, cy);
  bool moved = false;  // what the roadmap reads (membership, heights) changed
  if (l.count != count) {
    if (l.count > 0) free_nodes(l.first, l.count);
    l.first = count > 0 ? allocate_nodes(count) : -1;
    l.count = count;
    moved = true;
  }
  const double res = nav_.res;
  for (int k = 0; k < count; ++k) {
    const int u = l.first + k;
    const WorldModel::GroundLevel& g = c->ground[k];
    const Eigen::Vector3f p = node_position(cx, cy, g, res);
    moved = moved || nav_.graph.pos[u] != p;
    nav_.graph.pos[u] = p;
    nav_.ix[u] = cx;
    nav_.iy[u] = cy;
    nav_.frontier[u] = g.frontier ? 1 : 0;
    nav_.near_obstacle[u] = g.near_obstacle ? 1 : 0;
    nav_.tight[u] = g.fits ? 0 : 1;
  }
  if (moved) mark_block(cx, cy);
}

int IncrementalNavGraph::allocate_nodes(int count) {
  nav_.live += count;
  if (count < static_cast<int>(free_nodes_.size()) && !free_nodes_[count].empty()) {
    const int first = free_nodes_[count].back();
    free_nodes_[count].pop_back();
    freed_ -= count;
    for (int u = first; u < first + count; ++u) nav_.alive[u] = 1;
    return first;
  }
  const int first = nav_.graph.size();
  const int n = first + count;
  nav_.graph.pos.resize(n, Eigen::Vector3f::Zero());
  nav_.ix.resize(n, 0);
  nav_.iy.resize(n, 0);
  nav_.frontier.resize(n, 0);
  nav_.near_obstacle.resize(n, 0);
  nav_.steep.resize(n, 0);
  nav_.tight.resize(n, 0);
  nav_.alive.resize(n, 1);
  for (int u = first; u < n; ++u) nav_.graph.offsets.push_back(NavGraph::kSlots * (u + 1));
  nav_.graph.targets.resize(static_cast<size_t>(NavGraph::kSlots) * n, -1);
  nav_.graph.costs.resize(static_cast<size_t>(NavGraph::kSlots) * n, 0.f);
  return first;
}

void IncrementalNavGraph::free_nodes(int first, int count) {
  for (int u = first; u < first + count; ++u) {
    nav_.alive[u] = 0;
    nav_.frontier[u] = 0;
    nav_.steep[u] = 0;
    for (int e = NavGraph::kSlots * u; e < NavGraph::kSlots * (u + 1); ++e) {
      nav_.graph.targets[e] = -1;
      nav_.graph.costs[e] = 0;
    }
    if (u < static_cast<int>(roadmap_.node_of_fine.size())) roadmap_.node_of_fine[u] = -1;
  }
  if (count >= static_cast<int>(free_nodes_.size())) free_nodes_.resize(count + 1);
  free_nodes_[count].push_back(first);
  freed_ += count;
  nav_.live -= count;
}

IncrementalNavGraph::Block& IncrementalNavGraph::block_of_column(int cx, int cy) {
  const int bx = floor_div(cx, block_cells_), by = floor_div(cy, block_cells_);
  const auto [index, inserted] = block_index_.try_emplace(pack_key({bx, by, 0}), static_cast<uint32_t>(blocks_.size()));
  if (inserted) {
    blocks_.emplace_back();
    blocks_.back().bx = bx;
    blocks_.back().by = by;
  }
  return blocks_[*index];
}

void IncrementalNavGraph::mark_block(int cx, int cy) {
  if (!keep_roadmap_) return;
  Block& b = block_of_column(cx, cy);
  if (b.patch_stamp == stamp_) return;
  b.patch_stamp = stamp_;
  dirty_blocks_.push_back(static_cast<int>(&b - blocks_.data()));
}

template <class F>
void IncrementalNavGraph::for_each_block_node(const Block& b, F&& f) const {
  for (int cx = b.bx * block_cells_; cx < (b.bx + 1) * block_cells_; ++cx) {
    for (int cy = b.by * block_cells_; cy < (b.by + 1) * block_cells_; ++cy) {
      const NavGraph::Levels* l = nav_.levels.find(cx, cy);
      if (l == nullptr) continue;
      for (int k = 0; k < l->count; ++k) f(l->first + k);
    }
  }
}

int IncrementalNavGraph::allocate_patch() {
  if (!free_patches_.empty()) {
    const int p = free_patches_.back();
    free_patches_.pop_back();
    return p;
  }
  roadmap_.graph.pos.emplace_back(Eigen::Vector3f::Zero());
  roadmap_.fine_rep.push_back(-1);
  patch_adjacency_.emplace_back();
  return static_cast<int>(roadmap_.fine_rep.size()) - 1;
}

void IncrementalNavGraph::recompute_patches(Block& b) {
  for (int p : b.patches) {
    roadmap_.fine_rep[p] = -1;
    patch_adjacency_[p].clear();
    free_patches_.push_back(p);
  }
  b.patches.clear();
  // Union-find over the block's nodes joined by edges inside the block.
  std::vector<int> nodes;
  for_each_block_node(b, [&](int u) { nodes.push_back(u); });
  if (nodes.empty()) return;
  std::vector<int>& local = roadmap_.node_of_fine;  // borrowed as node -> local index while grouping
  for (size_t i = 0; i < nodes.size(); ++i) local[nodes[i]] = -2 - static_cast<int>(i);
  std::vector<int> uf(nodes.size());
  std::iota(uf.begin(), uf.end(), 0);
  auto find = [&](int a) {
    while (uf[a] != a) a = uf[a] = uf[uf[a]];
    return a;
  };
  for (size_t i = 0; i < nodes.size(); ++i) {
    const int u = nodes[i];
    for (int e = NavGraph::kSlots * u; e < NavGraph::kSlots * (u + 1); ++e) {
      const int v = nav_.graph.targets[e];
      if (v < 0 || local[v] > -2) continue;  // not in this block
      if (!has_edge(nav_.graph, v, u)) continue;  // one way only: not a patch's join (nav_graph.hpp)
      const int a = find(static_cast<int>(i)), c = find(-2 - local[v]);
      if (a != c) uf[std::max(a, c)] = std::min(a, c);
    }
  }
  // Patches in order of their first node; centroid, then the representative.
  std::vector<int> patch_of_root(nodes.size(), -1);
  std::vector<Eigen::Vector3d> centroid;
  std::vector<int> members, patch_of(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) {
    const int r = find(static_cast<int>(i));
    if (patch_of_root[r] < 0) {
      patch_of_root[r] = static_cast<int>(centroid.size());
      centroid.emplace_back(Eigen::Vector3d::Zero());
      members.push_back(0);
    }
    patch_of[i] = patch_of_root[r];
    centroid[patch_of[i]] += nav_.graph.pos[nodes[i]].cast<double>();
    ++members[patch_of[i]];
  }
  std::vector<int> rep(centroid.size(), -1);
  std::vector<double> best(centroid.size(), 1e300);
  for (size_t p = 0; p < centroid.size(); ++p) centroid[p] /= members[p];
  for (size_t i = 0; i < nodes.size(); ++i) {
    const int p = patch_of[i];
    const double d = (nav_.graph.pos[nodes[i]].cast<double>() - centroid[p]).squaredNorm();
    if (better_representative(nav_, nodes[i], d, rep[p], best[p])) {
      best[p] = d;
      rep[p] = nodes[i];
    }
  }
  for (size_t p = 0; p < centroid.size(); ++p) {
    const int id = allocate_patch();
    b.patches.push_back(id);
    roadmap_.fine_rep[id] = rep[p];
    roadmap_.graph.pos[id] = nav_.graph.pos[rep[p]];
  }
  for (size_t i = 0; i < nodes.size(); ++i) local[nodes[i]] = b.patches[patch_of[i]];
}

void IncrementalNavGraph::recompute_adjacency(Block& b) {
  for (int p : b.patches) patch_adjacency_[p].clear();
  for_each_block_node(b, [&](int u) {
    const int p = roadmap_.node_of_fine[u];
    for (int e = NavGraph::kSlots * u; e < NavGraph::kSlots * (u + 1); ++e) {
      const int v = nav_.graph.targets[e];
      if (v < 0) continue;
      const int q = roadmap_.node_of_fine[v];
      if (q >= 0 && q != p) patch_adjacency_[p].push_back(q);
    }
  });
  for (int p : b.patches) {
    std::vector<int>& a = patch_adjacency_[p];
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
  }
}

void IncrementalNavGraph::update_roadmap() {
  roadmap_.node_of_fine.resize(nav_.graph.size(), -1);
  stats_.roadmap_blocks = static_cast<int>(dirty_blocks_.size());
  for (int b : dirty_blocks_) recompute_patches(blocks_[b]);
  // Patch ids of a recomputed block changed: its neighbours' edges into it too.
  std::vector<int> adjacency_blocks;
  for (int b : dirty_blocks_) {
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        const uint32_t* n = block_index_.find(pack_key({blocks_[b].bx + dx, blocks_[b].by + dy, 0}));
        if (n == nullptr || blocks_[*n].adjacency_stamp == stamp_) continue;
        blocks_[*n].adjacency_stamp = stamp_;
        adjacency_blocks.push_back(static_cast<int>(*n));
      }
    }
  }
  for (int b : adjacency_blocks) recompute_adjacency(blocks_[b]);
  dirty_blocks_.clear();
  // The roadmap graph from the adjacency lists (small: one node per patch).
  Graph& g = roadmap_.graph;
  const int m = static_cast<int>(roadmap_.fine_rep.size());
  g.offsets.assign(m + 1, 0);
  g.targets.clear();
  g.costs.clear();
  for (int p = 0; p < m; ++p) {
    for (int q : patch_adjacency_[p]) {
      g.targets.push_back(q);
      g.costs.push_back((g.pos[p] - g.pos[q]).norm());
    }
    g.offsets[p + 1] = static_cast<int>(g.targets.size());
  }
}

NavGraph canonical_nav_graph(const NavGraph& in) {
  std::vector<std::pair<uint64_t, NavGraph::Levels>> columns;
  columns.reserve(static_cast<size_t>(in.live_nodes()));
  in.levels.for_each([&](int cx, int cy, const NavGraph::Levels& l) {
    if (l.count > 0) columns.emplace_back(pack_key({cx, cy, 0}), l);
  });
  std::sort(columns.begin(), columns.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  NavGraph out;
  out.res = in.res;
  std::vector<int> new_id(in.graph.size(), -1);
  std::vector<int> old_id;
  old_id.reserve(static_cast<size_t>(in.live_nodes()));
  for (const auto& [key, l] : columns) {
    const Index3 ci = unpack_key(key);
    NavGraph::Levels& nl = out.levels.get(ci.x, ci.y);
    nl.first = static_cast<int>(old_id.size());
    nl.count = l.count;
    for (int k = 0; k < l.count; ++k) {
      new_id[l.first + k] = static_cast<int>(old_id.size());
      old_id.push_back(l.first + k);
    }
  }
  const int n = static_cast<int>(old_id.size());
  out.live = n;
  out.graph.pos.resize(n);
  out.ix.resize(n);
  out.iy.resize(n);
  out.frontier.resize(n);
  out.near_obstacle.resize(n);
  out.steep.resize(n);
  out.tight.resize(n);
  out.alive.assign(n, 1);
  out.graph.offsets.resize(n + 1);
  out.graph.targets.resize(static_cast<size_t>(NavGraph::kSlots) * n);
  out.graph.costs.resize(static_cast<size_t>(NavGraph::kSlots) * n);
  for (int u = 0; u < n; ++u) {
    const int o = old_id[u];
    out.graph.pos[u] = in.graph.pos[o];
    out.ix[u] = in.ix[o];
    out.iy[u] = in.iy[o];
    out.frontier[u] = in.frontier[o];
    out.near_obstacle[u] = in.near_obstacle[o];
    out.steep[u] = in.steep[o];
    out.tight[u] = in.tight[o];
    out.graph.offsets[u] = NavGraph::kSlots * u;
    for (int s = 0; s < NavGraph::kSlots; ++s) {
      const int t = in.graph.targets[NavGraph::kSlots * o + s];
      out.graph.targets[NavGraph::kSlots * u + s] = t < 0 ? -1 : new_id[t];
      out.graph.costs[NavGraph::kSlots * u + s] = t < 0 ? 0.f : in.graph.costs[NavGraph::kSlots * o + s];
    }
  }
  out.graph.offsets[n] = NavGraph::kSlots * n;
  return out;
}

}  // namespace muitare::explore
