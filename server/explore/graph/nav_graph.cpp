#include "server/explore/graph/nav_graph.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace muitare::explore {

namespace {
uint64_t column_key(int ix, int iy) { return pack_key({ix, iy, 0}); }
constexpr double kBridgeGapM = 1.0;

int floor_div(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// The level of column (ix, iy) closest in height to z within max_dz, as a node id; -1 if none.
int level_near(const NavGraph& nav, const WorldModel& world, int ix, int iy, float z, float max_dz) {
  auto it = nav.first_node.find(column_key(ix, iy));
  if (it == nav.first_node.end()) return -1;
  const WorldModel::Column* c = world.column(ix, iy);
  int best = -1;
  float best_dz = max_dz;
  for (size_t k = 0; k < c->ground.size(); ++k) {
    const float dz = std::abs(c->ground[k].z - z);
    if (dz <= best_dz) {
      best_dz = dz;
      best = it->second + static_cast<int>(k);
    }
  }
  return best;
}
}  // namespace

NavGraph build_nav_graph(const WorldModel& world) {
  const ExploreConfig& cfg = world.config();
  NavGraph nav;
  nav.res = cfg.column_size_m;
  const double res = cfg.column_size_m;
  // Lidar ring gaps on the ground: up to this many never-observed columns in a row are bridged.
  const int max_gap = std::max(1, static_cast<int>(std::lround(kBridgeGapM / res)));
  // Nodes, in a deterministic order (sorted column keys) so that ids and results do not depend on hashing.
  std::vector<uint64_t> keys;
  keys.reserve(world.columns().size());
  for (const auto& [key, c] : world.columns()) {
    if (!c.ground.empty()) keys.push_back(key);
  }
  std::sort(keys.begin(), keys.end());
  std::vector<const WorldModel::Column*> node_column;
  std::vector<int> node_level;
  for (uint64_t key : keys) {
    const WorldModel::Column& c = world.columns().at(key);
    const Index3 ci = unpack_key(key);
    nav.first_node[key] = nav.graph.size();
    nav.level_count[key] = static_cast<int>(c.ground.size());
    for (size_t k = 0; k < c.ground.size(); ++k) {
      nav.graph.pos.emplace_back(static_cast<float>((ci.x + 0.5) * res), static_cast<float>((ci.y + 0.5) * res),
                                 c.ground[k].z);
      nav.ix.push_back(ci.x);
      nav.iy.push_back(ci.y);
      nav.frontier.push_back(c.ground[k].frontier ? 1 : 0);
      node_column.push_back(&c);
      node_level.push_back(static_cast<int>(k));
    }
  }
  const int n = nav.graph.size();
  const float step = static_cast<float>(cfg.max_step_m);
  const float slope = static_cast<float>(std::tan(cfg.max_slope_deg * M_PI / 180.0));
  const float penalty = static_cast<float>(cfg.obstacle_penalty_m);
  const float clear = static_cast<float>(cfg.clearance_m);
  nav.graph.offsets.assign(1, 0);
  nav.graph.offsets.reserve(n + 1);
  for (int u = 0; u < n; ++u) {
    const float z = nav.graph.pos[u].z();
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        if (dx == 0 && dy == 0) continue;
        const float dist = static_cast<float>(res * std::sqrt(double(dx * dx + dy * dy)));
        const float max_dz = std::max(step, slope * dist);
        int v = level_near(nav, world, nav.ix[u] + dx, nav.iy[u] + dy, z, max_dz);
        float len = dist;
        if (v >= 0 && dx != 0 && dy != 0) {
          // No corner squeezing: both orthogonal neighbours must be traversable at this height.
          if (level_near(nav, world, nav.ix[u] + dx, nav.iy[u], z, max_dz) < 0 ||
              level_near(nav, world, nav.ix[u], nav.iy[u] + dy, z, max_dz) < 0)
            v = -1;
        }
        for (int gap = 1; v < 0 && (dx == 0 || dy == 0) && gap <= max_gap; ++gap) {
          // A ring gap: bridge never-observed columns.
          if (WorldModel::observed_near(world.column(nav.ix[u] + gap * dx, nav.iy[u] + gap * dy), z, 1.5f, clear))
            break;
          len = (gap + 1) * dist;
          v = level_near(nav, world, nav.ix[u] + (gap + 1) * dx, nav.iy[u] + (gap + 1) * dy, z,
                         std::max(step, slope * len));
        }
        if (v < 0) continue;
        const float dz = nav.graph.pos[v].z() - z;
        float cost = std::sqrt(len * len + dz * dz);
        if (node_column[v]->ground[node_level[v]].near_obstacle) cost += penalty;
        nav.graph.targets.push_back(v);
        nav.graph.costs.push_back(cost);
      }
    }
    nav.graph.offsets.push_back(static_cast<int>(nav.graph.targets.size()));
  }
  return nav;
}

int NavGraph::find_node(const Eigen::Vector3d& p, double below, double above, int radius_cells) const {
  if (!p.allFinite()) return -1;
  int cx = 0, cy = 0;
  if (!grid_index(p.x(), res, &cx) || !grid_index(p.y(), res, &cy)) return -1;
  int best = -1;
  double best_d = 1e300;
  for (int r = 0; r <= radius_cells && best < 0; ++r) {
    for (int dx = -r; dx <= r; ++dx) {
      for (int dy = -r; dy <= r; ++dy) {
        if (std::max(std::abs(dx), std::abs(dy)) != r) continue;
        const uint64_t key = column_key(cx + dx, cy + dy);
        auto it = first_node.find(key);
        if (it == first_node.end()) continue;
        const int count = level_count.at(key);
        for (int k = 0; k < count; ++k) {
          const int v = it->second + k;
          const double dz = graph.pos[v].z() - p.z();
          if (dz < -below || dz > above) continue;
          const double d = (graph.pos[v].cast<double>() - p).norm();
          if (d < best_d) {
            best_d = d;
            best = v;
          }
        }
      }
    }
  }
  return best;
}

Roadmap build_roadmap(const NavGraph& nav, int block_cells) {
  const Graph& g = nav.graph;
  const int n = g.size();
  const int B = std::max(1, block_cells);
  Roadmap rm;
  std::vector<int> uf(n);
  std::iota(uf.begin(), uf.end(), 0);
  auto find = [&](int a) {
    while (uf[a] != a) a = uf[a] = uf[uf[a]];
    return a;
  };
  auto same_block = [&](int a, int b) {
    return floor_div(nav.ix[a], B) == floor_div(nav.ix[b], B) && floor_div(nav.iy[a], B) == floor_div(nav.iy[b], B);
  };
  for (int u = 0; u < n; ++u) {
    for (int e = g.offsets[u]; e < g.offsets[u + 1]; ++e) {
      const int v = g.targets[e];
      if (same_block(u, v)) {
        const int a = find(u), b = find(v);
        if (a != b) uf[std::max(a, b)] = std::min(a, b);
      }
    }
  }
  // Patches, numbered in order of their smallest member (deterministic).
  std::vector<int> patch_of_root(n, -1);
  rm.node_of_fine.assign(n, -1);
  std::vector<Eigen::Vector3d> centroid;
  std::vector<int> members;
  for (int u = 0; u < n; ++u) {
    const int r = find(u);
    if (patch_of_root[r] < 0) {
      patch_of_root[r] = static_cast<int>(centroid.size());
      centroid.emplace_back(Eigen::Vector3d::Zero());
      members.push_back(0);
    }
    const int p = patch_of_root[r];
    rm.node_of_fine[u] = p;
    centroid[p] += g.pos[u].cast<double>();
    ++members[p];
  }
  const int m = static_cast<int>(centroid.size());
  for (int p = 0; p < m; ++p) centroid[p] /= members[p];
  rm.fine_rep.assign(m, -1);
  std::vector<double> best(m, 1e300);
  for (int u = 0; u < n; ++u) {
    const int p = rm.node_of_fine[u];
    const double d = (g.pos[u].cast<double>() - centroid[p]).squaredNorm();
    if (d < best[p]) {
      best[p] = d;
      rm.fine_rep[p] = u;
    }
  }
  rm.graph.pos.resize(m);
  for (int p = 0; p < m; ++p) rm.graph.pos[p] = g.pos[rm.fine_rep[p]];
  // Edges between patches joined by a traversability edge; cost = distance between representatives.
  std::vector<std::pair<int, int>> pairs;
  for (int u = 0; u < n; ++u) {
    for (int e = g.offsets[u]; e < g.offsets[u + 1]; ++e) {
      const int a = rm.node_of_fine[u], b = rm.node_of_fine[g.targets[e]];
      if (a != b) pairs.emplace_back(a, b);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  rm.graph.offsets.assign(m + 1, 0);
  for (const auto& [a, b] : pairs) ++rm.graph.offsets[a + 1];
  for (int p = 0; p < m; ++p) rm.graph.offsets[p + 1] += rm.graph.offsets[p];
  rm.graph.targets.resize(pairs.size());
  rm.graph.costs.resize(pairs.size());
  std::vector<int> fill(rm.graph.offsets.begin(), rm.graph.offsets.end() - 1);
  for (const auto& [a, b] : pairs) {
    const int e = fill[a]++;
    rm.graph.targets[e] = b;
    rm.graph.costs[e] = (rm.graph.pos[a] - rm.graph.pos[b]).norm();
  }
  return rm;
}

}  // namespace muitare::explore
