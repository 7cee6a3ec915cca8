#include "server/explore/graph/nav_graph.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

namespace muitare::explore {

namespace {
constexpr double kBridgeGapM = 1.0;
// See slope_continues(): the ground beyond a steep edge must slope at least this fraction as much.
constexpr float kSlopeContinuesFraction = 0.4f;
// Slot order: the 8 neighbouring directions.
constexpr int kDirs[NavGraph::kSlots][2] = {{-1, -1}, {-1, 0}, {-1, 1}, {0, -1}, {0, 1}, {1, -1}, {1, 0}, {1, 1}};

int floor_div(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
}  // namespace

NavEdgeRule::NavEdgeRule(const ExploreConfig& cfg)
    : res(cfg.column_size_m),
      step(static_cast<float>(cfg.max_step_m)),
      slope_tan(static_cast<float>(std::tan(cfg.max_slope_deg * M_PI / 180.0))),
      penalty(static_cast<float>(cfg.obstacle_penalty_m)),
      clear(static_cast<float>(cfg.clearance_m)),
      limit_surface_slope(cfg.limit_surface_slope),
      max_gap(std::max(1, static_cast<int>(std::lround(kBridgeGapM / cfg.column_size_m)))) {
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy) reach.emplace_back(dx, dy);
  for (int k = 2; k <= max_gap + 1; ++k) {
    reach.emplace_back(k, 0);
    reach.emplace_back(-k, 0);
    reach.emplace_back(0, k);
    reach.emplace_back(0, -k);
  }
  // Edges read their targets' steepness, which reads the targets' neighbours: a 5 x 5 neighbourhood.
  for (int dx = -2; dx <= 2; ++dx)
    for (int dy = -2; dy <= 2; ++dy)
      if (std::max(std::abs(dx), std::abs(dy)) == 2) reach.emplace_back(dx, dy);
}

int NavGraph::level_near(int cx, int cy, float z, float max_dz) const {
  const Levels* l = levels.find(cx, cy);
  if (l == nullptr || l->count == 0) return -1;
  int best = -1;
  float best_dz = max_dz;
  for (int k = 0; k < l->count; ++k) {
    const float dz = std::abs(graph.pos[l->first + k].z() - z);
    if (dz <= best_dz) {
      best_dz = dz;
      best = l->first + k;
    }
  }
  return best;
}

Eigen::Vector3f node_position(int cx, int cy, const WorldModel::GroundLevel& g, double res) {
  return {static_cast<float>((cx + 0.5) * res) + g.offset_x, static_cast<float>((cy + 0.5) * res) + g.offset_y, g.z};
}

bool compute_steepness(NavGraph& nav, const NavEdgeRule& rule, int u) {
  const float z = nav.graph.pos[u].z();
  const int ux = nav.ix[u], uy = nav.iy[u];
  const float max_dz = std::max(rule.step, rule.slope_tan * static_cast<float>(rule.res));
  // Central differences of the surface height over the two neighbours on each axis (both must exist: at a
  // rim or a step with one side unobserved there is no slope to measure).
  float g2 = 0;
  for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}}) {
    const int a = nav.level_near(ux + dx, uy + dy, z, max_dz), b = nav.level_near(ux - dx, uy - dy, z, max_dz);
    if (a < 0 || b < 0) continue;
    const float g = (nav.graph.pos[a].z() - nav.graph.pos[b].z()) / static_cast<float>(2 * rule.res);
    g2 += g * g;
  }
  const char steep = rule.limit_surface_slope && g2 > rule.slope_tan * rule.slope_tan ? 1 : 0;
  const bool changed = nav.steep[u] != steep;
  nav.steep[u] = steep;
  return changed;
}

// Whether the height change from u to its neighbour v (direction dx, dy) continues beyond them: the ground
// before u (u - d to u) or after v (v to v + d) slopes the same way at least kSlopeContinuesFraction as much.
bool slope_continues(const NavGraph& nav, const NavEdgeRule& rule, int u, int v, int dx, int dy) {
  const float zu = nav.graph.pos[u].z(), zv = nav.graph.pos[v].z(), dz = zv - zu;
  const float dist = static_cast<float>(rule.res * std::sqrt(double(dx * dx + dy * dy)));
  const float max_dz = std::max(rule.step, rule.slope_tan * dist);
  const float want = kSlopeContinuesFraction * dz * dz;
  const int b = nav.level_near(nav.ix[u] - dx, nav.iy[u] - dy, zu - dz, max_dz);
  if (b >= 0 && (zu - nav.graph.pos[b].z()) * dz >= want) return true;
  const int a = nav.level_near(nav.ix[v] + dx, nav.iy[v] + dy, zv + dz, max_dz);
  return a >= 0 && (nav.graph.pos[a].z() - zv) * dz >= want;
}

bool compute_node_edges(NavGraph& nav, const WorldModel& world, const NavEdgeRule& rule, int u) {
  const float z = nav.graph.pos[u].z();
  const int ux = nav.ix[u], uy = nav.iy[u];
  bool changed = false;
  for (int s = 0; s < NavGraph::kSlots; ++s) {
    const int dx = kDirs[s][0], dy = kDirs[s][1];
    const float dist = static_cast<float>(rule.res * std::sqrt(double(dx * dx + dy * dy)));
    const float max_dz = std::max(rule.step, rule.slope_tan * dist);
    int v = nav.level_near(ux + dx, uy + dy, z, max_dz);
    float len = dist;
    if (v >= 0 && dx != 0 && dy != 0) {
      // No corner squeezing: both orthogonal neighbours must be traversable at this height.
      if (nav.level_near(ux + dx, uy, z, max_dz) < 0 || nav.level_near(ux, uy + dy, z, max_dz) < 0) v = -1;
    }
    for (int gap = 1; v < 0 && (dx == 0 || dy == 0) && gap <= rule.max_gap; ++gap) {
      // A ring gap: bridge never-observed columns.
      if (WorldModel::observed_near(world.column(ux + gap * dx, uy + gap * dy), z, 1.5f, rule.clear)) break;
      len = (gap + 1) * dist;
      v = nav.level_near(ux + (gap + 1) * dx, uy + (gap + 1) * dy, z, std::max(rule.step, rule.slope_tan * len));
    }
    // A height change above the step limit is a slope only where the ground goes on sloping that way before
    // u or after v: a ramp's side or a kerb between flat ground on both sides is a step (at 0.5 m columns a
    // 0.2 m kerb looks like a 22 degree slope), which the vehicle cannot climb.
    if (v >= 0 && len == dist && std::abs(nav.graph.pos[v].z() - z) > rule.step && !slope_continues(nav, rule, u, v, dx, dy))
      v = -1;
    // No entering ground steeper than max_slope_deg or too tight for the robot's footprint.
    if (v >= 0 && (nav.steep[v] || nav.tight[v])) v = -1;
    // Two nodes that fit can still pinch between them (offsets on either side of a thin wall's end): near
    // obstacles, the footprint must fit at the edge's midpoint too.
    if (v >= 0 && (nav.near_obstacle[u] || nav.near_obstacle[v])) {
      const Eigen::Vector3f mid = 0.5f * (nav.graph.pos[u] + nav.graph.pos[v]);
      if (!world.footprint_fits(mid.x(), mid.y(), std::min(z, nav.graph.pos[v].z()))) v = -1;
    }
    float cost = 0;
    if (v >= 0) {
      // The edge's length (grid length, or the distance of the nodes when a footprint offset moved one;
      // never below the Euclidean distance, as A* needs) plus the obstacle penalty.
      const auto offset = [&](int w) {
        return nav.graph.pos[w].x() != static_cast<float>((nav.ix[w] + 0.5) * rule.res) ||
               nav.graph.pos[w].y() != static_cast<float>((nav.iy[w] + 0.5) * rule.res);
      };
      const float lxy = offset(u) || offset(v) ? (nav.graph.pos[v].head<2>() - nav.graph.pos[u].head<2>()).norm() : len;
      const float dz = nav.graph.pos[v].z() - z;
      cost = std::sqrt(lxy * lxy + dz * dz);
      if (nav.near_obstacle[v]) cost += rule.penalty;
    }
    const int e = NavGraph::kSlots * u + s;
    if (nav.graph.targets[e] != v || nav.graph.costs[e] != cost) {
      nav.graph.targets[e] = v;
      nav.graph.costs[e] = cost;
      changed = true;
    }
  }
  return changed;
}

NavGraph build_nav_graph(const WorldModel& world) {
  const ExploreConfig& cfg = world.config();
  NavGraph nav;
  nav.res = cfg.column_size_m;
  const double res = cfg.column_size_m;
  // Nodes in the order of their packed column keys (x, then y; levels by height), as before the incremental
  // graph: the planners break ties by node id, so this keeps from-scratch plans what they were.
  std::vector<std::pair<uint64_t, const WorldModel::Column*>> columns;
  columns.reserve(world.column_count());
  world.for_each_column([&](int cx, int cy, const WorldModel::Column& c) {
    if (!c.ground.empty()) columns.emplace_back(pack_key({cx, cy, 0}), &c);
  });
  std::sort(columns.begin(), columns.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [key, cp] : columns) {
    const WorldModel::Column& c = *cp;
    const Index3 ci = unpack_key(key);
    const int cx = ci.x, cy = ci.y;
    NavGraph::Levels& l = nav.levels.get(cx, cy);
    l.first = nav.graph.size();
    l.count = static_cast<int>(c.ground.size());
    for (const WorldModel::GroundLevel& g : c.ground) {
      nav.graph.pos.push_back(node_position(cx, cy, g, res));
      nav.ix.push_back(cx);
      nav.iy.push_back(cy);
      nav.frontier.push_back(g.frontier ? 1 : 0);
      nav.near_obstacle.push_back(g.near_obstacle ? 1 : 0);
      nav.steep.push_back(0);
      nav.tight.push_back(g.fits ? 0 : 1);
      nav.alive.push_back(1);
    }
  }
  const int n = nav.graph.size();
  nav.live = n;
  nav.graph.offsets.resize(n + 1);
  for (int u = 0; u <= n; ++u) nav.graph.offsets[u] = NavGraph::kSlots * u;
  nav.graph.targets.assign(static_cast<size_t>(NavGraph::kSlots) * n, -1);
  nav.graph.costs.assign(static_cast<size_t>(NavGraph::kSlots) * n, 0.f);
  const NavEdgeRule rule(cfg);
  for (int u = 0; u < n; ++u) compute_steepness(nav, rule, u);
  for (int u = 0; u < n; ++u) compute_node_edges(nav, world, rule, u);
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
        if (!index_in_range({cx + dx, cy + dy, 0})) continue;
        const Levels* l = levels.find(cx + dx, cy + dy);
        if (l == nullptr) continue;
        for (int k = 0; k < l->count; ++k) {
          const int v = l->first + k;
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

bool better_representative(const NavGraph& nav, int a, double da, int b, double db) {
  if (b < 0) return true;
  if (da != db) return da < db;
  return std::make_tuple(nav.ix[a], nav.iy[a], nav.graph.pos[a].z()) <
         std::make_tuple(nav.ix[b], nav.iy[b], nav.graph.pos[b].z());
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
      if (v >= 0 && same_block(u, v) && has_edge(g, v, u)) {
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
    if (!nav.alive[u]) continue;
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
    if (p < 0) continue;
    const double d = (g.pos[u].cast<double>() - centroid[p]).squaredNorm();
    if (better_representative(nav, u, d, rm.fine_rep[p], best[p])) {
      best[p] = d;
      rm.fine_rep[p] = u;
    }
  }
  rm.graph.pos.resize(m);
  for (int p = 0; p < m; ++p) rm.graph.pos[p] = g.pos[rm.fine_rep[p]];
  // Edges between patches joined by a traversability edge; cost = distance between representatives.
  std::vector<std::pair<int, int>> pairs;
  for (int u = 0; u < n; ++u) {
    if (rm.node_of_fine[u] < 0) continue;
    for (int e = g.offsets[u]; e < g.offsets[u + 1]; ++e) {
      if (g.targets[e] < 0) continue;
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
