#include "server/explore/local/local_planner.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "server/explore/local/occlusion_grid.hpp"
#include "server/explore/local/open_path_tsp.hpp"
#include "server/explore/local/set_cover.hpp"

namespace muitare::explore {

namespace {
struct Target {
  Eigen::Vector3f p;  // the point a viewpoint must see
  int weight = 1;
  bool frontier = false;
  uint64_t cell = 0;
  uint32_t voxel = 0;         // surface voxel id (surface targets)
  uint64_t frontier_key = 0;  // WorldModel::frontier_key (frontier targets)
};

bool inside(const Eigen::Vector3f& p, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
}
}  // namespace

LocalPlan LocalPlanner::plan(const WorldModel& world, const NavGraph& nav, const LocalPlanRequest& req) {
  LocalPlan out;
  const Graph& g = nav.graph;
  if (req.agent_node < 0 || req.agent_node >= g.size()) return out;
  const ExploreConfig& cfg = config_;
  const Eigen::Vector3f agent = g.pos[req.agent_node];
  const Eigen::Vector3f half(static_cast<float>(cfg.local_horizon_half_xy_m),
                             static_cast<float>(cfg.local_horizon_half_xy_m),
                             static_cast<float>(cfg.local_horizon_half_z_m));
  const Eigen::Vector3f lo = agent - half, hi = agent + half;
  out.horizon_lo = lo;
  out.horizon_hi = hi;

  // 1. Reachable ground in the horizon (paths may use a margin around it).
  const Eigen::Vector3f margin(static_cast<float>(cfg.local_path_margin_m), static_cast<float>(cfg.local_path_margin_m), 0);
  const Eigen::Vector3f plo = lo - margin, phi = hi + margin;
  auto in_path_region = [&](int v) { return inside(g.pos[v], plo, phi); };
  search_.run(g, req.agent_node, in_path_region);
  std::vector<int> reachable;
  for (int v : search_.reached()) {
    if (inside(g.pos[v], lo, hi)) reachable.push_back(v);
  }
  std::sort(reachable.begin(), reachable.end());

  // 2. Candidate viewpoints on a grid of viewpoint_spacing_m (the agent's own node is candidate 0).
  const int spacing = std::max(1, static_cast<int>(std::lround(cfg.viewpoint_spacing_m / nav.res)));
  std::vector<int> cand{req.agent_node};
  for (int v : reachable) {
    if (v != req.agent_node && nav.ix[v] % spacing == 0 && nav.iy[v] % spacing == 0) cand.push_back(v);
  }
  out.candidates = static_cast<int>(cand.size());

  // 3. Targets: uncovered surface voxels and frontiers in the horizon; the obstacle voxels for occlusion.
  const float sensor_h = static_cast<float>(cfg.sensor_height_m);
  OcclusionGrid occ(lo - Eigen::Vector3f::Constant(1), hi + Eigen::Vector3f(1, 1, 1 + sensor_h),
                    static_cast<float>(cfg.voxel_size_m));
  std::vector<Target> targets;
  const Index3 c0 = world.cell_index(lo.cast<double>()), c1 = world.cell_index(hi.cast<double>());
  for (int cx = c0.x; cx <= c1.x; ++cx) {
    for (int cy = c0.y; cy <= c1.y; ++cy) {
      for (int cz = c0.z; cz <= c1.z; ++cz) {
        const std::vector<uint32_t>* vox = world.cell_voxels(pack_key({cx, cy, cz}));
        if (vox == nullptr) continue;
        for (uint32_t id : *vox) {
          const WorldModel::SurfaceVoxel& v = world.voxels()[id];
          const Eigen::Vector3f m = v.mean();
          if (!inside(m, lo, hi + Eigen::Vector3f(0, 0, sensor_h))) continue;
          if (!world.is_ground_voxel(v)) occ.add_obstacle(m, v.z_min, v.z_max);
          if (!v.resolved()) targets.push_back({m, 1, false, v.cell, id, 0});
        }
      }
    }
  }
  for (int v : reachable) {
    if (!nav.frontier[v]) continue;
    const uint64_t fk = world.frontier_key(nav.ix[v], nav.iy[v], g.pos[v].z());
    if (world.frontier_given_up(fk)) continue;
    targets.push_back({g.pos[v] + Eigen::Vector3f(0, 0, sensor_h), std::max(1, cfg.frontier_weight), true,
                       world.cell_key(g.pos[v].cast<double>()), 0, fk});
  }
  out.targets = static_cast<int>(targets.size());

  // 4. What each candidate sees: range, vertical field of view, line of sight.
  const float range2 = static_cast<float>(cfg.coverage_range_m * cfg.coverage_range_m);
  const float frange2 = static_cast<float>(cfg.frontier_view_range_m * cfg.frontier_view_range_m);
  const float tan_fov = static_cast<float>(std::tan(cfg.vertical_fov_half_deg * M_PI / 180.0));
  const float vres = static_cast<float>(cfg.voxel_size_m);
  std::vector<std::vector<int>> sees(cand.size());
  std::vector<char> coverable(targets.size(), 0);
  // kTargetVisits: the agent's own position (candidate 0) is no viewpoint: what it should see there is judged
  // by the scan it sends from there (VisitLedger), not by its pose, which runs ahead of the map (cause 2).
  for (size_t c = req.judge_from_pose ? 0 : 1; c < cand.size(); ++c) {
    const Eigen::Vector3f s = g.pos[cand[c]] + Eigen::Vector3f(0, 0, sensor_h);
    for (size_t t = 0; t < targets.size(); ++t) {
      const Eigen::Vector3f d = targets[t].p - s;
      const float d2 = d.squaredNorm();
      if (d2 > (targets[t].frontier ? frange2 : range2)) continue;
      const float horiz = std::sqrt(d.x() * d.x() + d.y() * d.y());
      if (!targets[t].frontier && std::abs(d.z()) > tan_fov * horiz) continue;
      if (!occ.line_of_sight(s, targets[t].p, 0.0f, targets[t].frontier ? 0.5f * vres : vres)) continue;
      sees[c].push_back(static_cast<int>(t));
      coverable[t] = 1;
    }
  }
  if (req.judge_from_pose) {
    // What the agent's own position sees should already be covered by its scans; what is not, is given up.
    for (int t : sees[0]) {
      coverable[t] = 0;
      if (targets[t].frontier) {
        out.give_up_frontiers.push_back(targets[t].frontier_key);
      } else {
        out.give_up_voxels.push_back(targets[t].voxel);
      }
    }
    sees[0].clear();
  }
  // A target only a viewpoint of too little total gain sees is not worth a visit: not coverable either.
  {
    std::vector<char> worth(targets.size(), 0);
    for (size_t c = 1; c < cand.size(); ++c) {
      int gain = 0;
      for (int t : sees[c]) gain += coverable[t] ? targets[t].weight : 0;
      if (gain < std::max(1, cfg.min_viewpoint_gain)) continue;
      for (int t : sees[c]) worth[t] = 1;
    }
    for (size_t t = 0; t < targets.size(); ++t) coverable[t] = coverable[t] && worth[t];
  }
  std::vector<int> weight(targets.size());
  for (size_t t = 0; t < targets.size(); ++t) {
    const bool mine = req.allowed_cells == nullptr ||
                      std::binary_search(req.allowed_cells->begin(), req.allowed_cells->end(), targets[t].cell);
    weight[t] = coverable[t] && mine ? targets[t].weight : 0;
    out.coverable += coverable[t];
    if (coverable[t] && !targets[t].frontier) out.coverable_voxels.push_back(targets[t].voxel);
  }

  std::sort(out.coverable_voxels.begin(), out.coverable_voxels.end());
  for (size_t t = 0; t < targets.size(); ++t) {
    if (coverable[t] && targets[t].frontier) out.coverable_frontiers.push_back(targets[t].frontier_key);
    if (coverable[t]) out.coverable_cells.push_back(targets[t].cell);
    else out.unseeable.push_back({targets[t].cell, {targets[t].frontier, targets[t].frontier ? targets[t].frontier_key : targets[t].voxel}});
  }
  std::sort(out.coverable_cells.begin(), out.coverable_cells.end());
  std::sort(out.coverable_frontiers.begin(), out.coverable_frontiers.end());
  out.coverable_cells.erase(std::unique(out.coverable_cells.begin(), out.coverable_cells.end()), out.coverable_cells.end());
  if (req.judge_from_pose) {
    // Cells wholly in the horizon (in xy, and at the agent's level) with nothing coverable are exhausted.
    // The cell's box is its layer's (world cell_bounds: layers follow the floors found; in a one-level world
    // the plain cell_size_z_m grid, as before). With the plain grid's box instead, a layer that starts low
    // (campus-patch: canopies and roofs found as floors, layer 1 at 1.7-3.6 m) looked 5 m up and was never
    // judged, so its cells kept the run from completing with 100 % seen.
    for (const auto& [key, counts] : world.cells()) {
      if (counts.exhausted) continue;
      const WorldModel::CellBox box = world.cell_bounds(unpack_key(key));
      const Eigen::Vector3d& cmin = box.min;
      const Eigen::Vector3d& cmax = box.max;
      if (cmin.x() < lo.x() || cmin.y() < lo.y() || cmax.x() > hi.x() || cmax.y() > hi.y()) continue;
      if (cmax.z() < agent.z() - 1.0 || cmin.z() > agent.z() + cfg.clearance_m + 1.0) continue;
      if (!std::binary_search(out.coverable_cells.begin(), out.coverable_cells.end(), key)) out.exhausted_cells.push_back(key);
    }
    std::sort(out.exhausted_cells.begin(), out.exhausted_cells.end());
  }

  // 5. Where the local path hands over to the global path: the last global waypoint before the global
  // path first leaves the horizon, if it is reachable inside the horizon, and never past the first anchor.
  int exit_node = -1;
  {
    const std::vector<int>& gp = req.global_path_nodes;
    size_t first_out = gp.size();
    for (size_t i = 0; i < gp.size(); ++i) {
      if (gp[i] < 0 || gp[i] >= g.size() || !inside(g.pos[gp[i]], lo, hi)) {
        first_out = i;
        break;
      }
    }
    if (req.global_first_anchor_index >= 0)
      first_out = std::min(first_out, static_cast<size_t>(req.global_first_anchor_index) + 1);
    for (size_t i = first_out; i-- > 0;) {
      if (search_.dist(gp[i]) < kInfCost) {
        exit_node = gp[i];
        out.global_resume_index = static_cast<int>(i + 1);
        break;
      }
    }
    if (exit_node < 0 && !gp.empty()) out.global_resume_index = 0;
    if (out.global_resume_index >= static_cast<int>(gp.size())) out.global_resume_index = -1;
  }

  // 6. Randomized repeated greedy set cover; keep the solution whose tour (Euclidean estimate) is shortest
  // among those covering nearly the most.
  std::vector<int> forced;
  if (req.has_committed) {
    float best_d = static_cast<float>(1.5 * cfg.viewpoint_spacing_m);
    int best_c = -1;
    for (size_t c = 1; c < cand.size(); ++c) {
      const float dc = (g.pos[cand[c]] - req.committed).norm();
      if (dc > best_d) continue;
      int gain = 0;
      for (int t : sees[c]) gain += weight[t];
      if (gain >= std::max(1, cfg.min_viewpoint_gain)) {
        best_d = dc;
        best_c = static_cast<int>(c);
      }
    }
    if (best_c < 0 && req.keep_committed) {
      float bd = static_cast<float>(1.5 * cfg.viewpoint_spacing_m);
      int best_v = -1;
      for (int v : search_.reached()) {
        const float dv = (g.pos[v] - req.committed).norm();
        if (dv < bd) {
          bd = dv;
          best_v = v;
        }
      }
      if (best_v >= 0 && best_v != req.agent_node) {
        const auto it = std::find(cand.begin(), cand.end(), best_v);
        best_c = static_cast<int>(it - cand.begin());
        if (it == cand.end()) {
          cand.push_back(best_v);
          sees.emplace_back();
        }
      }
    }
    if (best_c >= 0) forced.push_back(best_c);
  }
  std::mt19937_64 rng(req.seed);
  std::vector<SetCoverResult> solutions;
  int best_weight = 0;
  for (int r = 0; r < std::max(1, cfg.greedy_repetitions); ++r) {
    solutions.push_back(greedy_set_cover(sees, weight, cfg.min_viewpoint_gain, r == 0 ? 1 : cfg.greedy_top_k,
                                         cfg.max_viewpoints, rng, forced));
    best_weight = std::max(best_weight, solutions.back().covered_weight);
  }
  auto euclid_tour = [&](const std::vector<int>& chosen) {
    std::vector<int> nodes{req.agent_node};
    for (int c : chosen) nodes.push_back(cand[c]);
    if (exit_node >= 0) nodes.push_back(exit_node);
    const int n = static_cast<int>(nodes.size());
    std::vector<double> d(n * n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) d[i * n + j] = (g.pos[nodes[i]] - g.pos[nodes[j]]).norm();
    if (!forced.empty() && n > 2)
      for (int j = 2; j < n; ++j) d[j] += 1e6;  // the committed viewpoint (chosen[0]) comes first
    const std::vector<int> order = solve_open_path(d, n, exit_node >= 0);
    return path_cost(d, n, order);
  };
  const SetCoverResult* chosen = nullptr;
  double chosen_len = 1e300;
  for (const SetCoverResult& s : solutions) {
    if (s.covered_weight < 0.95 * best_weight) continue;
    const double len = euclid_tour(s.chosen);
    if (len < chosen_len) {
      chosen_len = len;
      chosen = &s;
    }
  }
  out.covered_weight = chosen ? chosen->covered_weight : 0;

  // 7. Exact open path through the chosen viewpoints on the traversability graph.
  std::vector<int> nodes{req.agent_node};
  if (chosen) {
    for (int c : chosen->chosen) {
      if (cand[c] != req.agent_node) nodes.push_back(cand[c]);
    }
  }
  out.viewpoints = static_cast<int>(nodes.size()) - 1;
  if (exit_node >= 0 && exit_node != req.agent_node) nodes.push_back(exit_node);
  const bool fixed_end = exit_node >= 0 && exit_node != req.agent_node;
  const int n = static_cast<int>(nodes.size());
  if (n <= 1) return out;
  std::vector<double> d(n * n, 0);
  std::vector<std::vector<std::vector<int>>> legs(n, std::vector<std::vector<int>>(n));
  // Row 0 is the reachability search from the agent (the same search run to the end: what it settled
  // before all of nodes were settled is what an early exit would give). A fixed end's row is never read
  // (the path ends there). The other rows search the region's compact copy (the same searches, faster).
  for (int j = 0; j < n; ++j) {
    const float dist = search_.dist(nodes[j]);
    d[j] = dist < kInfCost ? dist : 1e6;
    if (j != 0) legs[0][j] = search_.path_to(nodes[j]);
  }
  const int rows = fixed_end ? n - 1 : n;
  if (rows > 1) region_.build(g, search_.reached(), in_path_region);
  std::vector<int> local_nodes(n);
  for (int j = 0; j < n; ++j) local_nodes[j] = region_.local(nodes[j]);
  const bool compact = region_.exact() &&
                       std::find(local_nodes.begin(), local_nodes.end(), -1) == local_nodes.end();
  for (int i = 1; i < rows; ++i) {
    if (compact) {
      leg_search_.run(region_.graph(), local_nodes[i], [](int) { return true; }, kInfCost, local_nodes);
    } else {
      leg_search_.run(g, nodes[i], in_path_region, kInfCost, nodes);
    }
    for (int j = 0; j < n; ++j) {
      const float dist = leg_search_.dist(compact ? local_nodes[j] : nodes[j]);
      d[i * n + j] = dist < kInfCost ? dist : 1e6;
      if (i == j) continue;
      legs[i][j] = leg_search_.path_to(compact ? local_nodes[j] : nodes[j]);
      if (compact)
        for (int& v : legs[i][j]) v = region_.global(v);
    }
  }
  if (rows > 1) region_.clear();
  if (!forced.empty() && out.viewpoints > 0 && cand[forced[0]] != req.agent_node)
    for (int j = 2; j < n; ++j) d[j] += 1e6;  // nodes[1] is the committed viewpoint: first
  const std::vector<int> order = solve_open_path(d, n, fixed_end);
  if (out.viewpoints > 0 && order.size() > 1) out.first_viewpoint = nodes[order[1]];
  // The viewpoints in path order with the targets each was chosen for.
  for (size_t k = 1; k < order.size(); ++k) {
    const int node = nodes[order[k]];
    if (fixed_end && order[k] == n - 1) continue;  // the hand-over node
    const auto c = std::find_if(cand.begin(), cand.end(), [&](int v) { return v == node; });
    if (c == cand.end()) continue;
    LocalPlan::Viewpoint vp;
    vp.node = node;
    for (int t : sees[c - cand.begin()])
      if (weight[t] > 0)
        vp.targets.push_back({targets[t].frontier, targets[t].frontier ? targets[t].frontier_key : targets[t].voxel});
    out.chosen.push_back(std::move(vp));
  }
  out.path_nodes.push_back(req.agent_node);
  for (size_t k = 1; k < order.size(); ++k) {
    const std::vector<int>& leg = legs[order[k - 1]][order[k]];
    for (size_t s = 1; s < leg.size(); ++s) out.path_nodes.push_back(leg[s]);
  }
  return out;
}

}  // namespace muitare::explore
