#include "server/explore/submap_planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_map>

#include "server/explore/global/global_planner.hpp"
#include "server/explore/graph/incremental_nav_graph.hpp"
#include "server/explore/graph/keep_out.hpp"
#include "server/explore/graph/nav_graph.hpp"
#include "server/explore/local/local_planner.hpp"
#include "server/explore/world/grid_alignment.hpp"
#include "server/explore/world/world_model.hpp"

namespace muitare::explore {

namespace {
double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
// How far below / above an agent's pose its ground may be (the pose may be the body or the sensor).
constexpr double kGroundBelowPose = 2.5;
constexpr double kGroundAbovePose = 0.5;
constexpr int kGroundSearchCells = 2;
// Session-4 rule: an agent this close to the approach node of a cell without reachable ground counts as there.
constexpr float kFarAnchorArrivalM = 3.0f;
// A teammate's body reaches this far below its pose (the pose may be its base or its sensor).
constexpr float kTeammateBelowPoseM = 0.6f;
// A keep-out disc holds the ground nodes this far below / above its centre (one floor, not the next).
constexpr float kKeepOutBandM = 1.0f;
// A way round a teammate is judged against its disc this much smaller: a way along the rim (nodes at exactly
// the radius, chords of diagonal steps dipping 7 cm into a 1 m disc) keeps the bodies 0.3-0.4 m apart and
// counts as round it (keep_out.hpp, segment_enters).
constexpr float kWayInsetM = 0.1f;
// A blocked stretch is taken from the agent's last path only if the agent is this close to that path.
constexpr float kBlockedNearPathM = 3.0f;
// At most this many blocked stretches are kept per agent (the oldest go first).
constexpr size_t kMaxBlockedPerAgent = 8;

// The point of segment a-b nearest to c (horizontally).
Eigen::Vector3f nearest_on_segment(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c) {
  const Eigen::Vector2f d = (b - a).head<2>();
  const float len2 = d.squaredNorm();
  const float t = len2 > 0 ? std::clamp((c - a).head<2>().dot(d) / len2, 0.0f, 1.0f) : 0.0f;
  return a + t * (b - a);
}
float horizontal_d2(const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return (a - b).head<2>().squaredNorm(); }

// Costs a teammate's keep-out disc for the agent standing at self_node: only the ground nearer to the teammate
// than to the agent (so the agent can always move away from it), never the agent's own node.
void penalize_teammate(ScopedEdgeCosts& costs, const NavGraph& nav, int self_node, const Eigen::Vector3f& mate,
                       double radius_m, double penalty_m) {
  const Eigen::Vector3f self = nav.graph.pos[self_node];
  const KeepOutDisc disc{mate, static_cast<float>(radius_m), kKeepOutBandM, kKeepOutBandM};
  costs.penalize_disc(nav, disc, static_cast<float>(penalty_m), [&](int v) {
    return v != self_node && horizontal_d2(nav.graph.pos[v], mate) < horizontal_d2(nav.graph.pos[v], self);
  });
}
}  // namespace

const char* to_string(AgentStatus s) {
  switch (s) {
    case AgentStatus::kExploring: return "exploring";
    case AgentStatus::kWaiting: return "waiting";
    case AgentStatus::kReturning: return "returning";
    case AgentStatus::kDone: return "done";
    case AgentStatus::kNoTraversableNeighbourhood: return "no_traversable_neighbourhood";
    case AgentStatus::kNoPose: return "no_pose";
    case AgentStatus::kInvalidPose: return "invalid_pose";
  }
  return "?";
}

const char* to_string(PlanMode m) { return m == PlanMode::kCooperative ? "cooperative" : "independent"; }

namespace {
VisitLedgerConfig ledger_config(const ExploreConfig& c) {
  VisitLedgerConfig l;
  l.tolerance_m = c.visit_tolerance_m;
  l.scan_wait_s = c.scan_wait_s;
  return l;
}
}  // namespace

SubmapPlanner::SubmapPlanner(const ExploreConfig& config)
    : config_(config),
      world_(std::make_unique<WorldModel>(config)),
      nav_(std::make_unique<IncrementalNavGraph>(config, /*keep_roadmap=*/false)),
      ledger_(ledger_config(config)) {}
SubmapPlanner::~SubmapPlanner() = default;
SubmapPlanner::SubmapPlanner(SubmapPlanner&&) noexcept = default;
SubmapPlanner& SubmapPlanner::operator=(SubmapPlanner&&) noexcept = default;

void SubmapPlanner::add_scan(AgentId agent, const Eigen::Isometry3d& T_M_S, std::span<const Eigen::Vector3f> points_S) {
  std::vector<Eigen::Vector3f> others;  // the team's other robots, at their latest poses
  for (const auto& [id, st] : agents_) {
    if (id != agent && st.has_pose && st.position_M.allFinite())
      others.push_back(st.position_M.cast<float>() - Eigen::Vector3f(0, 0, kTeammateBelowPoseM));
  }
  world_->set_exclusions(std::move(others));
  if (!grid_fixed_ && config_.align_grid_to_walls) {
    if (const auto yaw = dominant_wall_yaw(T_M_S, points_S)) {
      R_G_M_ = Eigen::AngleAxisd(-*yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      grid_fixed_ = true;
    }
  }
  Eigen::Isometry3d T_G_S = T_M_S;
  T_G_S.linear() = R_G_M_ * T_M_S.linear();
  T_G_S.translation() = R_G_M_ * T_M_S.translation();
  dropped_points_ += world_->add_scan(T_G_S, points_S);
  // The scan's origin judges the viewpoints chosen there (keyframe pose, not the pose that runs ahead).
  if (config_.completion_rule == CompletionRule::kTargetVisits)
    ledger_.add_scan(agent, (T_G_S.translation() - Eigen::Vector3d(0, 0, world_->sensor_height_m())).cast<float>());
}

void SubmapPlanner::set_agent_pose(AgentId agent, const Eigen::Isometry3d& T_M_A) {
  set_agent_position(agent, T_M_A.translation());
}

void SubmapPlanner::set_agent_position(AgentId agent, const Eigen::Vector3d& position_M) {
  // Before the first scan fixes the grid, G = M; a start given then stays where it was said to be.
  const Eigen::Vector3d p_M = to_G(position_M);
  AgentState& a = agents_[agent];
  if (!a.has_pose && p_M.allFinite()) a.start_M = p_M;
  a.has_pose = a.has_pose || p_M.allFinite();
  a.position_M = p_M;  // may be NaN: reported as kInvalidPose by plan()
}

void SubmapPlanner::forget_agent(AgentId agent) {
  agents_.erase(agent);
  last_routes_.erase(agent);
}

bool SubmapPlanner::report_blocked(AgentId agent, const Eigen::Vector3d& position_M, double now_s) {
  auto it = agents_.find(agent);
  const Eigen::Vector3f p = to_G(position_M).cast<float>();
  if (it == agents_.end() || it->second.last_path.empty() || !p.allFinite() || !std::isfinite(now_s)) {
    ++keep_out_.blocked_without_path;
    return false;
  }
  AgentState& st = it->second;
  const std::vector<Eigen::Vector3f>& path = st.last_path;
  // Where on its last path the agent stands: the nearest point of the polyline.
  size_t seg = 0;
  Eigen::Vector3f foot = path[0];
  float best = horizontal_d2(path[0], p);
  for (size_t k = 0; k + 1 < path.size(); ++k) {
    const Eigen::Vector3f q = nearest_on_segment(path[k], path[k + 1], p);
    if (const float d2 = horizontal_d2(q, p); d2 < best) {
      best = d2;
      seg = k;
      foot = q;
    }
  }
  if (best > kBlockedNearPathM * kBlockedNearPathM) {
    ++keep_out_.blocked_without_path;
    return false;
  }
  // Disc centres every blocked_radius_m from blocked_start_m to blocked_ahead_m ahead along the path.
  AgentState::Blocked b;
  b.where = p;
  b.until_s = now_s + config_.blocked_memory_s;
  const float step = static_cast<float>(std::max(0.1, config_.blocked_radius_m));
  float want = static_cast<float>(std::max(0.0, config_.blocked_start_m));
  const float last = static_cast<float>(config_.blocked_ahead_m);
  float walked = 0;
  Eigen::Vector3f cur = foot;
  for (size_t k = seg; k + 1 < path.size() && want <= last + 1e-4f;) {
    const float len = (path[k + 1] - cur).norm();
    if (len > 0 && walked + len >= want) {
      b.centres.push_back(cur + (path[k + 1] - cur) * ((want - walked) / len));
      want += step;
      continue;
    }
    walked += len;
    cur = path[++k];
  }
  if (b.centres.empty()) {  // the path ended where the agent stands
    ++keep_out_.blocked_without_path;
    return false;
  }
  if (st.blocked.size() >= kMaxBlockedPerAgent) st.blocked.erase(st.blocked.begin());
  st.blocked.push_back(std::move(b));
  ++keep_out_.blocked_stretches;
  return true;
}

bool SubmapPlanner::replan_due(double now_s) const { return now_s - last_plan_s_ >= config_.replan_period_s; }

size_t SubmapPlanner::surface_voxels() const { return world_->voxels().size(); }
size_t SubmapPlanner::covered_surface_voxels() const { return world_->covered_voxels(); }
size_t SubmapPlanner::scan_points_dropped() const { return dropped_points_; }

SubmapPlanner::CellStatus SubmapPlanner::cell_status(const Eigen::Vector3d& p_M) {
  world_->update();
  auto it = world_->cells().find(world_->cell_key(to_G(p_M)));
  if (it == world_->cells().end()) return CellStatus::kUnexplored;
  switch (cell_state(it->second, config_)) {
    case CellState::kUnexplored: return CellStatus::kUnexplored;
    case CellState::kExploring: return CellStatus::kExploring;
    case CellState::kExplored: return CellStatus::kExplored;
  }
  return CellStatus::kUnexplored;
}

PathResult SubmapPlanner::plan_path(const Eigen::Vector3d& from_M, const Eigen::Vector3d& to_M) {
  PathResult r;
  if (!from_M.allFinite() || !to_M.allFinite()) {
    r.message = "start or goal not finite";
    return r;
  }
  world_->update();
  nav_->update(*world_);
  const NavGraph nav = canonical_nav_graph(nav_->nav());
  const int s = nav.find_node(to_G(from_M), kGroundBelowPose, kGroundAbovePose, kGroundSearchCells);
  const int t = nav.find_node(to_G(to_M), kGroundBelowPose, kGroundAbovePose, kGroundSearchCells);
  if (s < 0 || t < 0) {
    r.message = s < 0 ? "no traversable ground near the start" : "no traversable ground near the goal";
    return r;
  }
  float len = 0;
  const std::vector<int> nodes = astar(nav.graph, s, t, &len);
  if (nodes.empty()) {
    r.message = "goal not reachable on the traversability graph";
    return r;
  }
  r.found = true;
  r.length_m = len;
  for (int v : nodes) r.path_M.push_back(this->to_M(nav.graph.pos[v].cast<double>()));
  return r;
}

// Surface the lidar can never cover: a voxel higher above every ground level near it than the sensor height
// plus coverage_range * sin(vertical half FOV) (3.8 m with a 0.72 m sensor, 12 m and 15 degrees) is outside
// the field of view from any ground within coverage range. Such voxels (facades and tree tops above the
// street, seen from afar) kept campus-patch cells exploring for ever with 100 % of its volume seen; they are
// given up. The ground that counts is what the agents reach (roadmap nodes: roofs and tree tops read as
// ground too, and nobody stands there), in the cell columns within ceil(range / cell size) cells of the
// voxel's cell, a larger area than the range.
void SubmapPlanner::give_up_above_reach(const NavGraph& nav, const Roadmap& roadmap, std::span<const int> agent_nodes) {
  const double reach = world_->sensor_height_m() +
                       config_.coverage_range_m * std::sin(config_.vertical_fov_half_deg * M_PI / 180.0);
  const int n = std::max(1, static_cast<int>(std::ceil(config_.coverage_range_m / config_.cell_size_xy_m)));
  std::unordered_map<uint64_t, float> top;  // highest reachable ground per cell column (cx, cy, 0)
  top.reserve(256);
  std::vector<char> seen(roadmap.graph.size(), 0);
  DijkstraSearch search;
  for (int f : agent_nodes) {
    if (f < 0 || f >= static_cast<int>(roadmap.node_of_fine.size()) || seen[roadmap.node_of_fine[f]]) continue;
    search.run_all(roadmap.graph, roadmap.node_of_fine[f]);
    for (int r : search.reached()) {
      if (seen[r]) continue;
      seen[r] = 1;
      const Eigen::Vector3f p = nav.graph.pos[roadmap.fine_rep[r]];
      const Index3 ci = world_->cell_index(p.cast<double>());
      auto [it, inserted] = top.try_emplace(pack_key({ci.x, ci.y, 0}), p.z());
      if (!inserted) it->second = std::max(it->second, p.z());
    }
  }
  std::vector<uint32_t> give_up;
  for (const auto& [key, counts] : world_->cells()) {
    if (counts.uncovered <= 0 || cell_state(counts, config_) != CellState::kExploring) continue;
    const Index3 ci = unpack_key(key);
    bool any = false;
    float ground = -1e30f;
    for (int dx = -n; dx <= n; ++dx)
      for (int dy = -n; dy <= n; ++dy)
        if (auto it = top.find(pack_key({ci.x + dx, ci.y + dy, 0})); it != top.end()) {
          any = true;
          ground = std::max(ground, it->second);
        }
    if (!any) continue;  // no ground known near it: nothing to judge by
    const std::vector<uint32_t>* ids = world_->cell_voxels(key);
    if (ids == nullptr) continue;
    for (uint32_t id : *ids) {
      const WorldModel::SurfaceVoxel& v = world_->voxels()[id];
      if (!v.resolved() && v.z_min > ground + reach) give_up.push_back(id);
    }
  }
  for (uint32_t id : give_up) world_->give_up_voxel(id);
  verdicts_.voxels_above_reach += static_cast<int>(give_up.size());
}

bool SubmapPlanner::resolved(const TargetRef& t) const {
  if (t.frontier) return !world_->frontier_live(t.key);
  return t.key >= world_->voxels().size() || world_->voxels()[t.key].resolved();
}

int SubmapPlanner::give_up(const std::vector<TargetRef>& targets, int* cells_explored) {
  std::vector<uint64_t> cells;
  std::vector<TargetRef> live;
  const double res = config_.column_size_m;
  for (const TargetRef& t : targets) {
    if (resolved(t)) continue;
    live.push_back(t);
    if (!t.frontier) {
      cells.push_back(world_->voxels()[t.key].cell);
    } else {
      const Index3 k = unpack_key(t.key);
      if (const WorldModel::Column* c = world_->column(k.x, k.y))
        for (const WorldModel::GroundLevel& g : c->ground)
          if (world_->frontier_key(k.x, k.y, g.z) == t.key)
            cells.push_back(world_->cell_key(Eigen::Vector3d((k.x + 0.5) * res, (k.y + 0.5) * res, g.z)));
    }
  }
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  auto exploring = [&](uint64_t c) {
    auto it = world_->cells().find(c);
    return it != world_->cells().end() && cell_state(it->second, config_) == CellState::kExploring;
  };
  std::vector<char> before(cells.size());
  for (size_t i = 0; i < cells.size(); ++i) before[i] = exploring(cells[i]);
  for (const TargetRef& t : live) {
    if (t.frontier) world_->give_up_frontier(t.key);
    else world_->give_up_voxel(static_cast<uint32_t>(t.key));
  }
  for (size_t i = 0; i < cells.size(); ++i)
    if (before[i] && !exploring(cells[i])) ++*cells_explored;
  return static_cast<int>(live.size());
}

PlanResult SubmapPlanner::plan(double now_s, std::span<const AgentId> agent_ids, PlanMode mode) {
  PlanResult result;
  last_plan_s_ = now_s;
  ++plan_count_;
  const auto t_world = std::chrono::steady_clock::now();
  world_->update();
  // The graph's edges from the incremental update (only what the scans changed), numbered as a build from
  // scratch numbers them, so that plans stay what they were (the planners break ties by node id; with the
  // incremental numbering the oracle runs moved, docs/explore.md); the roadmap is rebuilt from it.
  nav_->update(*world_);
  // Copies (this plan's own): the keep-out costs below change them and are undone after.
  NavGraph nav = canonical_nav_graph(nav_->nav());
  Roadmap roadmap = build_roadmap(nav, std::max(1, static_cast<int>(std::lround(config_.roadmap_block_m / config_.column_size_m))));
  result.world_ms = ms_since(t_world);

  for (const auto& [key, counts] : world_->cells()) {
    switch (cell_state(counts, config_)) {
      case CellState::kUnexplored: ++result.cells_unexplored; break;
      case CellState::kExploring: ++result.cells_exploring; break;
      case CellState::kExplored: ++result.cells_explored; break;
    }
  }

  // Which agents can be planned for.
  result.agents.resize(agent_ids.size());
  std::vector<int> agent_node(agent_ids.size(), -1);
  std::vector<size_t> active;  // indices into agent_ids with a valid ground node
  for (size_t i = 0; i < agent_ids.size(); ++i) {
    AgentPlan& ap = result.agents[i];
    ap.agent = agent_ids[i];
    auto it = agents_.find(agent_ids[i]);
    if (it == agents_.end() || !it->second.has_pose) {
      ap.status = AgentStatus::kNoPose;
      continue;
    }
    if (!it->second.position_M.allFinite()) {
      ap.status = AgentStatus::kInvalidPose;
      continue;
    }
    agent_node[i] = nav.find_node(it->second.position_M, kGroundBelowPose, kGroundAbovePose, kGroundSearchCells);
    if (agent_node[i] < 0) {
      ap.status = AgentStatus::kNoTraversableNeighbourhood;
      continue;
    }
    active.push_back(i);
  }
  if (agent_ids.empty()) result.message = "no agents";
  if (nav.live_nodes() == 0) result.message = "empty map: no traversable ground yet";
  if (active.empty()) return result;

  {
    std::vector<int> nodes;
    for (size_t i : active) nodes.push_back(agent_node[i]);
    give_up_above_reach(nav, roadmap, nodes);
  }

  // Parked teammates as obstacles in the global routes: entering the roadmap patch of a teammate whose last
  // plan gave it nothing to do costs more (its own patch is where its search starts, so only the others'
  // patches cost it). Not for teammates that explore: a route takes tens of seconds to get anywhere, by then
  // they are elsewhere (with every teammate's patch costly, the synthetic 3-agent rooms run took 74 s, not 53).
  const bool keep_out = config_.teammates_as_obstacles && active.size() > 1;
  ScopedEdgeCosts road_costs(roadmap.graph);
  if (keep_out) {
    std::vector<int> patches;
    for (size_t i : active) {
      if (!agents_[agent_ids[i]].parked) continue;
      const int r = roadmap.node_of_fine[agent_node[i]];
      if (r < 0 || std::find(patches.begin(), patches.end(), r) != patches.end()) continue;
      patches.push_back(r);
      road_costs.penalize_node(r, static_cast<float>(config_.parked_teammate_roadmap_penalty_m));
    }
  }
  keep_out_.blocked_in_force = 0;

  // Visits since the last plan, judged on the scans now in the map: each unresolved target a visited
  // viewpoint was chosen for has had one more try; after target_attempts it is given up.
  std::map<AgentId, Eigen::Vector3f> agent_ground;
  for (size_t i : active) agent_ground[agent_ids[i]] = nav.graph.pos[agent_node[i]];
  const bool by_visits = config_.completion_rule == CompletionRule::kTargetVisits;
  VisitLedger::Judged judged;
  if (by_visits) judged = ledger_.judge(now_s, agent_ground);
  verdicts_.visits_by_scan += judged.by_scan;
  verdicts_.visits_standing += judged.standing;
  {
    std::vector<TargetRef> exhausted;
    for (const TargetRef& t : judged.tried)
      if (!resolved(t) && ledger_.count_attempt(t) >= std::max(1, config_.target_attempts)) exhausted.push_back(t);
    verdicts_.given_up_tried += give_up(exhausted, &verdicts_.exhausted_in_horizon);
  }

  // Global planner.
  const auto t_global = std::chrono::steady_clock::now();
  GlobalPlanRequest greq;
  greq.mode = mode;
  greq.seed = config_.seed;
  for (size_t i : active) {
    greq.agent_nodes.push_back(agent_node[i]);
    auto it = last_routes_.find(agent_ids[i]);
    greq.warm_start.push_back(it == last_routes_.end() ? std::vector<uint64_t>{} : it->second);
  }
  if (by_visits)
    greq.settled = [&](uint64_t cell, const Eigen::Vector3f& anchor) { return ledger_.cell_visited_at(cell, anchor); };
  GlobalPlanner global(config_);
  const GlobalPlan gplan = global.plan(*world_, nav, roadmap, greq);
  result.global_ms = ms_since(t_global);
  result.cells_unreachable = gplan.unreachable_cells;
  if (!gplan.message.empty()) result.message = gplan.message;

  // Local planner per agent, spliced with its global path.
  LocalPlanner local(config_);
  bool anything_to_do = gplan.routed_cells > 0;
  std::vector<LocalPlan> lplans(active.size());
  for (size_t a = 0; a < active.size(); ++a) {
    const size_t i = active[a];
    AgentPlan& ap = result.agents[i];
    last_routes_[ap.agent] = gplan.cells[a];
    const auto t_local = std::chrono::steady_clock::now();
    LocalPlanRequest lreq;
    lreq.agent_node = agent_node[i];
    lreq.global_path_nodes = gplan.path_nodes[a];
    lreq.global_first_anchor_index = by_visits ? gplan.first_anchor_index[a] : -1;
    lreq.judge_from_pose = !by_visits;
    lreq.seed = config_.seed * 7919 + plan_count_ * 131 + ap.agent;
    AgentState& st = agents_[ap.agent];
    if (st.has_committed &&
        (nav.graph.pos[agent_node[i]] - st.committed).norm() <= static_cast<float>(config_.voxel_size_m))
      st.has_committed = false;  // reached
    std::vector<uint64_t> allowed;
    if (mode == PlanMode::kCooperative && active.size() > 1) {
      allowed = gplan.cells[a];
      allowed.insert(allowed.end(), gplan.unassigned_cells.begin(), gplan.unassigned_cells.end());
      std::sort(allowed.begin(), allowed.end());
      lreq.allowed_cells = &allowed;
    }
    lreq.has_committed = st.has_committed;
    lreq.keep_committed = by_visits && st.has_committed &&
                          ledger_.live_viewpoint(ap.agent, st.committed, [&](const TargetRef& t) { return resolved(t); });
    lreq.committed = st.committed;
    // This agent's keep-out costs on the traversability graph: its teammates (the ground nearer to them than
    // to it) and its blocked stretches still in force; undone at the end of this agent's turn.
    ScopedEdgeCosts fine_costs(nav.graph);
    if (keep_out) {
      for (size_t j : active) {
        if (j == i) continue;
        const double penalty =
            agents_[agent_ids[j]].parked ? config_.parked_teammate_node_penalty_m : config_.teammate_node_penalty_m;
        penalize_teammate(fine_costs, nav, agent_node[i], nav.graph.pos[agent_node[j]], config_.teammate_keep_out_m,
                          penalty);
      }
    }
    std::erase_if(st.blocked, [&](const AgentState::Blocked& b) { return b.until_s <= now_s; });
    for (const AgentState::Blocked& b : st.blocked) {
      ++keep_out_.blocked_in_force;
      for (const Eigen::Vector3f& c : b.centres) {
        const KeepOutDisc disc{c, static_cast<float>(config_.blocked_radius_m), kKeepOutBandM, kKeepOutBandM};
        fine_costs.penalize_disc(nav, disc, static_cast<float>(config_.blocked_node_penalty_m),
                                 [&](int v) { return v != agent_node[i]; });
      }
    }
    lplans[a] = local.plan(*world_, nav, lreq);
    const LocalPlan& lp = lplans[a];
    if (by_visits) {
      for (const LocalPlan::Viewpoint& vp : lp.chosen) ledger_.choose_viewpoint(ap.agent, nav.graph.pos[vp.node], vp.targets, now_s);
      for (size_t c = 0; c < gplan.cells[a].size(); ++c)
        ledger_.choose_anchor(ap.agent, nav.graph.pos[gplan.anchor_nodes[a][c]], gplan.cells[a][c], now_s);
    }
    st.has_committed = lp.first_viewpoint >= 0;
    if (st.has_committed) st.committed = nav.graph.pos[lp.first_viewpoint];
    ap.local_ms = ms_since(t_local);
    result.local_ms += ap.local_ms;
    ap.viewpoints = lp.viewpoints;
    ap.assigned_cells = static_cast<int>(gplan.cells[a].size());
    ap.global_cost_m = gplan.cost[a];
    for (int v : lp.path_nodes) ap.path_M.push_back(nav.graph.pos[v].cast<double>());
    if (ap.path_M.empty() && lp.global_resume_index >= 0) {
      // The global path does not start inside the reachable horizon: reach its first waypoint by A*.
      const int goal = gplan.path_nodes[a][lp.global_resume_index];
      for (int v : astar(nav.graph, agent_node[i], goal)) ap.path_M.push_back(nav.graph.pos[v].cast<double>());
    }
    ap.local_waypoints = ap.path_M.size();
    if (lp.global_resume_index >= 0) {
      const std::vector<int>& gp = gplan.path_nodes[a];
      for (size_t k = static_cast<size_t>(lp.global_resume_index); k < gp.size(); ++k)
        ap.path_M.push_back(nav.graph.pos[gp[k]].cast<double>());
    }
    const bool busy = lp.viewpoints > 0 || !gplan.cells[a].empty();
    anything_to_do = anything_to_do || lp.viewpoints > 0;
    ap.status = busy ? AgentStatus::kExploring : AgentStatus::kWaiting;
    if (!busy) ap.path_M.clear(), ap.local_waypoints = 0;
  }
  // A visited cell anchor settles the cell: not routed again while its anchor stays where it is (the map did
  // not grow towards it). What no viewpoint sees there is not given up at once (a room whose door is not in
  // the map yet looks the same from outside), only with every agent idle of better work (below). (Settling
  // only when the visitor had nothing coverable in the cell, or nothing at all for a far cell, and anchors
  // judged by scans only: 10 of 30 in the sweep against 19, more stalls; docs/explore.md.)
  for (const VisitLedger::Judged::Cell& vc : judged.cells) ledger_.settle(vc.cell, vc.anchor);
  // What is left in visited cells (outside every horizon, or frontiers on ground nobody reaches) is given
  // up once every agent has been idle of better work for idle_give_up_s.
  if (by_visits) {
    // Idle: no viewpoint for anyone, and every cell routed to anyone visited (its anchor reached): nothing an
    // agent could still do would show more of what is left.
    bool idle = true;
    for (const LocalPlan& lp : lplans) idle = idle && lp.viewpoints == 0;
    for (const std::vector<uint64_t>& route : gplan.cells)
      for (uint64_t c : route) idle = idle && ledger_.cell_visited(c);
    if (!idle) {
      idle_since_s_ = -1;
    } else if (idle_since_s_ < 0) {
      idle_since_s_ = now_s;
    } else if (now_s - idle_since_s_ >= config_.idle_give_up_s) {
      idle_since_s_ = now_s;
      std::vector<TargetRef> left;
      for (const auto& [cell, visits] : ledger_.visited_cells()) {
        auto it = world_->cells().find(cell);
        if (it == world_->cells().end() || cell_state(it->second, config_) != CellState::kExploring) continue;
        if (const std::vector<uint32_t>* ids = world_->cell_voxels(cell))
          for (uint32_t id : *ids) left.push_back({false, id});
      }
      for (int v = 0; v < nav.graph.size(); ++v) {
        if (!nav.frontier[v]) continue;
        const uint64_t cell = world_->cell_key(nav.graph.pos[v].cast<double>());
        auto it = world_->cells().find(cell);
        if (!ledger_.cell_visited(cell) || it == world_->cells().end() ||
            cell_state(it->second, config_) != CellState::kExploring)
          continue;
        left.push_back({true, world_->frontier_key(nav.ix[v], nav.iy[v], nav.graph.pos[v].z())});
      }
      verdicts_.given_up_idle += give_up(left, &verdicts_.exhausted_at_approach);
    }
  }
  auto exhaust = [&](uint64_t cell, int* counter) {
    auto it = world_->cells().find(cell);
    if (it == world_->cells().end() || it->second.exhausted) return;
    if (cell_state(it->second, config_) == CellState::kExploring) ++*counter;
    world_->mark_exhausted(cell);
  };
  if (!by_visits) {
    // Session-4 rule. A cell approached from afar (no reachable ground near it) is exhausted once an agent
    // stands at its approach node and its local planner finds nothing coverable around it (no frontier that
    // could lead nearer, nothing in view): nearer than that no agent can get with what the map shows. (Per
    // cell instead: exhausted at once, since early on the nearest reachable node is where the agent stands.)
    for (size_t f = 0; f < gplan.far_cells.size(); ++f) {
      const Eigen::Vector3f anchor = nav.graph.pos[gplan.far_anchor_nodes[f]];
      for (size_t a = 0; a < active.size(); ++a) {
        if ((nav.graph.pos[agent_node[active[a]]] - anchor).norm() > kFarAnchorArrivalM) continue;
        if (lplans[a].coverable == 0) exhaust(gplan.far_cells[f], &verdicts_.exhausted_at_approach);
      }
    }
    for (const LocalPlan& lp : lplans) {
      for (uint64_t c : lp.exhausted_cells) exhaust(c, &verdicts_.exhausted_in_horizon);
      for (uint32_t v : lp.give_up_voxels) world_->give_up_voxel(v);
      for (uint64_t f : lp.give_up_frontiers) world_->give_up_frontier(f);
    }
  }
  // Cells no agent reaches at all: abandoned after cell_unreachable_abandon_s of it, until then they block
  // completion (a cell cut off for a moment, e.g. behind a teammate, is not given up).
  bool unreachable_pending = false;
  {
    std::map<uint64_t, double> still;
    for (uint64_t c : gplan.unreachable_cell_keys) {
      auto it = unreachable_since_.find(c);
      const double since = it == unreachable_since_.end() ? now_s : it->second;
      if (now_s - since >= config_.cell_unreachable_abandon_s) {
        exhaust(c, &verdicts_.abandoned_unreachable);
      } else {
        still[c] = since;
        unreachable_pending = true;
      }
    }
    unreachable_since_ = std::move(still);
  }
  result.cells_exhausted_in_horizon = verdicts_.exhausted_in_horizon;
  result.cells_exhausted_at_approach = verdicts_.exhausted_at_approach;
  result.cells_abandoned_unreachable = verdicts_.abandoned_unreachable;
  result.voxels_above_reach = verdicts_.voxels_above_reach;
  result.targets_given_up_tried = verdicts_.given_up_tried;
  result.targets_given_up_unseeable = verdicts_.given_up_unseeable;
  result.targets_given_up_idle = verdicts_.given_up_idle;
  result.visits_by_scan = verdicts_.visits_by_scan;
  result.visits_standing = verdicts_.visits_standing;
  result.visits_pending = ledger_.pending(agent_ground);

  // Completion: nothing routed, no local viewpoint anywhere, no cell waiting to be judged unreachable, and
  // no agent standing at a point whose scan is still to come (it may show what the map lacks).
  // Settled cells (visited, nothing coverable) block it until the idle rule gave up what is left in them.
  result.exploration_complete =
      !anything_to_do && !unreachable_pending && result.visits_pending == 0 && gplan.settled_cells == 0;
  if (result.exploration_complete) {
    for (size_t i : active) {
      AgentPlan& ap = result.agents[i];
      AgentState& st = agents_[ap.agent];
      ap.path_M.clear();
      ap.local_waypoints = 0;
      ap.status = AgentStatus::kDone;
      if (config_.on_complete != CompletionBehaviour::kReturnToStart || st.returned) continue;
      if ((st.position_M - st.start_M).norm() <= config_.arrival_radius_m) {
        st.returned = true;
        continue;
      }
      const int goal = nav.find_node(st.start_M, kGroundBelowPose, kGroundAbovePose, kGroundSearchCells);
      // The way home keeps off parked teammates (done ones stand at their starts).
      ScopedEdgeCosts home_costs(nav.graph);
      for (size_t j : active) {
        if (!keep_out || j == i || !agents_[agent_ids[j]].parked) continue;
        penalize_teammate(home_costs, nav, agent_node[i], nav.graph.pos[agent_node[j]], config_.teammate_keep_out_m,
                          config_.parked_teammate_node_penalty_m);
      }
      const std::vector<int> nodes = goal >= 0 ? astar(nav.graph, agent_node[i], goal) : std::vector<int>{};
      if (nodes.empty()) {
        result.message = "no path back to the start of an agent";
        continue;
      }
      for (int v : nodes) ap.path_M.push_back(nav.graph.pos[v].cast<double>());
      ap.local_waypoints = ap.path_M.size();
      ap.status = AgentStatus::kReturning;
    }
  }
  // No path through a teammate: the costs above shape the local path, but the global part that follows it
  // is straight lines between roadmap nodes. Where a path comes within teammate_keep_out_m of a teammate (at
  // ground nearer to it than to the agent), that stretch is planned again on the traversability graph with
  // the teammate's disc costly; if even that goes through, a path ends before a parked teammate (one whose
  // last plan gave it nothing to do, waiting or done: it will not move out of the way; the agent waits),
  // and is left as it is for a teammate that explores (it moves on; two agents meeting head-on would both
  // wait for good; the firmware's safety layer handles the meeting).
  if (keep_out) {
    for (size_t i : active) {
      AgentPlan& ap = result.agents[i];
      const Eigen::Vector3f self = nav.graph.pos[agent_node[i]];
      for (size_t j : active) {
        if (j == i || ap.path_M.size() < 2) continue;
        const bool parked = agents_[agent_ids[j]].parked;
        const Eigen::Vector3f mate = nav.graph.pos[agent_node[j]];
        const KeepOutDisc disc{mate, static_cast<float>(config_.teammate_keep_out_m), kKeepOutBandM, kKeepOutBandM};
        auto toward_mate = [&](const Eigen::Vector3f& q) {
          return disc.contains(q) && horizontal_d2(q, mate) < horizontal_d2(q, self);
        };
        size_t k = 1;
        for (; k < ap.path_M.size(); ++k)
          if (toward_mate(nearest_on_segment(ap.path_M[k - 1].cast<float>(), ap.path_M[k].cast<float>(), mate))) break;
        if (k == ap.path_M.size()) continue;
        // The first waypoint past the disc, and a way from path[k - 1] to it round the teammate.
        size_t m = k;
        while (m < ap.path_M.size() && disc.contains(ap.path_M[m].cast<float>())) ++m;
        bool repaired = false;
        if (m < ap.path_M.size()) {
          const int s0 = nav.find_node(ap.path_M[k - 1], kGroundBelowPose, kGroundAbovePose, kGroundSearchCells);
          const int t0 = nav.find_node(ap.path_M[m], kGroundBelowPose, kGroundAbovePose, kGroundSearchCells);
          ScopedEdgeCosts round_mate(nav.graph);
          round_mate.penalize_disc(nav, disc,
                                   static_cast<float>(parked ? config_.parked_teammate_node_penalty_m
                                                             : config_.teammate_node_penalty_m),
                                   [&](int v) { return v != agent_node[i]; });
          const std::vector<int> way = s0 >= 0 && t0 >= 0 ? astar(nav.graph, s0, t0) : std::vector<int>{};
          bool clear = !way.empty();
          for (size_t w = 1; w < way.size() && clear; ++w)
            clear = !segment_enters(disc, nav.graph.pos[way[w - 1]], nav.graph.pos[way[w]], kWayInsetM);
          if (clear) {
            std::vector<Eigen::Vector3d> spliced(ap.path_M.begin(), ap.path_M.begin() + static_cast<long>(k));
            for (size_t w = 1; w + 1 < way.size(); ++w) spliced.push_back(nav.graph.pos[way[w]].cast<double>());
            spliced.insert(spliced.end(), ap.path_M.begin() + static_cast<long>(m), ap.path_M.end());
            if (ap.local_waypoints >= k)
              ap.local_waypoints = std::min(spliced.size(), ap.local_waypoints + spliced.size() - ap.path_M.size());
            ap.path_M = std::move(spliced);
            ++keep_out_.paths_rerouted_round_teammate;
            repaired = true;
          }
        }
        if (!repaired && parked) {
          ap.path_M.resize(k);
          ap.local_waypoints = std::min(ap.local_waypoints, k);
          ++keep_out_.paths_held_for_teammate;
        }
      }
    }
  }
  for (size_t i : active) {
    AgentState& st = agents_[agent_ids[i]];
    const AgentPlan& ap = result.agents[i];
    st.parked = ap.status == AgentStatus::kWaiting || ap.status == AgentStatus::kDone;
    st.last_path.clear();
    for (const Eigen::Vector3d& p : ap.path_M) st.last_path.push_back(p.cast<float>());
  }
  for (AgentPlan& ap : result.agents)
    for (Eigen::Vector3d& p : ap.path_M) p = to_M(p);  // G -> M
  return result;
}

}  // namespace muitare::explore
