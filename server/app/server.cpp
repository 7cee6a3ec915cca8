#include "server/app/server.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_map>

namespace muitare::server {
namespace {

double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since).count();
}

bool nearly_equal(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const Eigen::Isometry3d d = a.inverse() * b;
  return d.translation().norm() < 0.05 && Eigen::AngleAxisd(d.rotation()).angle() < 0.005;
}

uint32_t solo_submap_id(const SegmentId& s) { return 0x80000000u | (uint32_t{s.agent} << 16) | (s.session & 0xFFFF); }

}  // namespace

Server::Server(const ServerConfig& config, can::Port& port)
    : config_(config), link_(std::make_unique<ServerLink>(port, config.link)) {
  if (auto ms = merge_strategy_of(config.strategy); ms && !config.oracle_merge) {
    merge::MergeConfig mc = config.merge;
    mc.strategy = *ms;
    merge_ = std::make_unique<merge::MergeEngine>(mc);
  }
}

Server::~Server() = default;

void Server::set_oracle(AgentId agent, uint16_t session, const Eigen::Isometry3d& T_common_A) {
  oracle_[SegmentId{agent, session}] = T_common_A;
}

void Server::step(TimeUs now) {
  const double now_s = static_cast<double>(now) * 1e-6;
  link_->poll(now);
  for (const auto& ev : link_->take_agent_events()) {
    if (ev.kind == AgentEventKind::kJoined || ev.kind == AgentEventKind::kRebooted) {
      session_of_[ev.agent] = ev.session;
      heard_since_s_[ev.agent] = ev.time_s;
      replan_now_ = true;
    }
  }
  if (config_.start_agents) {
    start_idle_agents(now);
    start_unheard_agents(now);
  }
  for (const auto& kf : link_->take_keyframes()) ingest(kf);
  // A blocked agent stands still without a path: plan now rather than at the next period, with the stretch
  // ahead of where it gave up as a temporary cost in its own plans (SubmapPlanner::report_blocked).
  for (const auto& blocked : link_->take_blocked_paths()) {
    ++stats_.paths_blocked;
    replan_now_ = true;
    if (note_blocked_stretch(blocked.agent, now_s)) ++stats_.blocked_stretches;
  }

  if (replan_now_ || now_s - last_plan_s_ >= config_.replan_period_s) {
    replan_now_ = false;
    last_plan_s_ = now_s;
    if (merge_) {
      std::vector<merge::AgentPose> poses;
      for (const auto& [agent, session] : session_of_) {
        if (auto T = agent_pose_A(agent)) poses.push_back({agent, *T});
      }
      merge_->update(now_s, poses);
      for (const auto& ev : merge_->take_events()) {
        if (ev.kind != merge::MergeEvent::Kind::kMerged) continue;
        MergeRecordEstimate m{ev.time_s, ev.a, ev.b, ev.T_Aa_Ab, 0};
        for (const auto& c : merge_->candidates())
          if (c.id == ev.candidate) m.verification_distance_m = c.verify_distance_m;
        merges_.push_back(m);
      }
    }
    const auto submaps = current_submaps();
    sync_planners(submaps);
    plan_and_send(now_s, submaps);
  }
}

// Idempotent and repeated until the agent's state shows it: kStart goes to every agent whose latest
// heartbeat says idle, again every start_retry_s while it still does (at most one per heartbeat, so
// 2 frames/s per idle agent at worst), at once for a new session.
void Server::start_idle_agents(TimeUs now) {
  const double now_s = static_cast<double>(now) * 1e-6;
  for (const auto& [agent, rec] : link_->registry().agents()) {
    if (!rec.online || rec.state != protocol::AgentState::kIdle) continue;
    auto [it, first] = start_sent_.try_emplace(agent);
    const bool new_session = first || it->second.session != rec.session;
    if (!new_session && now_s - it->second.time_s < config_.start_retry_s) continue;
    link_->send_command(agent, protocol::Command::kStart, now);
    ++stats_.starts_sent;
    if (!new_session) ++stats_.starts_resent;
    it->second = {rec.session, now_s};
  }
}

// A restarted server (or one whose agent's keyframes all went missing) knows an exploring agent it
// has no map of, and so plans nothing for it, while the agent, following an earlier server's plan,
// sends keyframes only when it moves. kStart, which changes nothing for an exploring agent's state, asks
// it for a keyframe now and to take this server's paths. Only after unheard_start_s without any
// keyframe of the agent's session, and then at that period: in a run without a restart the first
// keyframe arrives within a second or two of joining (a partial one within 2 s), so this does not fire.
void Server::start_unheard_agents(TimeUs now) {
  if (!(config_.unheard_start_s > 0)) return;
  const double now_s = static_cast<double>(now) * 1e-6;
  for (const auto& [agent, rec] : link_->registry().agents()) {
    if (!rec.online || rec.state != protocol::AgentState::kExploring) continue;
    auto heard = heard_since_s_.find(agent);
    if (heard == heard_since_s_.end() || now_s - heard->second < config_.unheard_start_s) continue;
    const Segment* seg = store_.segment(SegmentId{agent, rec.session});
    if (seg != nullptr && !seg->keyframes.empty()) continue;
    auto [it, first] = start_sent_.try_emplace(agent);
    if (!first && it->second.session == rec.session && now_s - it->second.time_s < config_.unheard_start_s) continue;
    link_->send_command(agent, protocol::Command::kStart, now);
    ++stats_.starts_sent;
    ++stats_.starts_unheard;
    it->second = {rec.session, now_s};
  }
}

void Server::ingest(const Keyframe& kf) {
  const AddOutcome out = store_.add(kf);
  if (out.verdict != KeyframeVerdict::kAccepted) {
    ++stats_.keyframes_rejected;
    return;
  }
  ++stats_.keyframes;
  session_of_[kf.agent] = static_cast<uint16_t>(kf.session);
  if (merge_) {
    const auto t0 = std::chrono::steady_clock::now();
    merge_->add_keyframe(kf);
    stats_.merge_ms.push_back(elapsed_ms(t0));
  }
  for (auto& [id, slot] : planners_) {
    auto it = slot.T_M_A.find(out.segment);
    if (it == slot.T_M_A.end()) continue;
    slot.planner->add_scan(kf.agent, it->second * kf.T_A_S, kf.points_S);
    break;
  }
  if (out.new_segment) replan_now_ = true;
}

std::vector<Server::SubmapView> Server::current_submaps() const {
  std::vector<SubmapView> views;
  const auto segments = store_.segment_ids();
  if (config_.oracle_merge) {
    SubmapView shared{1, {}};
    const Eigen::Isometry3d* T_common_anchor = nullptr;
    for (const auto& s : segments) {
      auto it = oracle_.find(s);
      if (it == oracle_.end()) {
        views.push_back({solo_submap_id(s), {{s, Eigen::Isometry3d::Identity()}}});
        continue;
      }
      if (!T_common_anchor) T_common_anchor = &it->second;
      shared.T_M_A[s] = T_common_anchor->inverse() * it->second;
    }
    if (!shared.T_M_A.empty()) views.insert(views.begin(), shared);
    return views;
  }
  if (!merge_) {
    for (const auto& s : segments) views.push_back({solo_submap_id(s), {{s, Eigen::Isometry3d::Identity()}}});
    return views;
  }
  for (const auto& sm : merge_->submaps()) {
    SubmapView v{sm.id, {}};
    for (const auto& m : sm.members) v.T_M_A[m.segment] = m.T_M_A;
    views.push_back(std::move(v));
  }
  return views;
}

void Server::sync_planners(const std::vector<SubmapView>& submaps) {
  std::map<uint32_t, PlannerSlot> next;
  for (const auto& sm : submaps) {
    auto old = planners_.find(sm.id);
    bool reusable = old != planners_.end() && old->second.T_M_A.size() == sm.T_M_A.size();
    if (reusable) {
      for (const auto& [seg, T] : sm.T_M_A) {
        auto it = old->second.T_M_A.find(seg);
        if (it == old->second.T_M_A.end() || !nearly_equal(it->second, T)) {
          reusable = false;
          break;
        }
      }
    }
    if (reusable) {
      next[sm.id] = std::move(old->second);
      continue;
    }
    // A new or changed sub-map: a fresh world model in the new frame, replayed from every member's keyframes.
    PlannerSlot slot;
    slot.T_M_A = sm.T_M_A;
    slot.planner = std::make_unique<explore::SubmapPlanner>(config_.explore);
    for (const auto& [seg, T_M_A] : sm.T_M_A) {
      slot.members.insert(seg);
      // The agent's start pose is its frame's origin: given first so "return to start" knows it.
      auto cur = session_of_.find(seg.agent);
      if (cur != session_of_.end() && cur->second == seg.session) slot.planner->set_agent_pose(seg.agent, T_M_A);
      const Segment* s = store_.segment(seg);
      if (!s) continue;
      for (const auto& k : s->keyframes) slot.planner->add_scan(seg.agent, T_M_A * k.T_A_S, k.points_S);
    }
    ++stats_.planner_rebuilds;
    next[sm.id] = std::move(slot);
  }
  planners_ = std::move(next);
}

bool Server::note_blocked_stretch(AgentId agent, double now_s) {
  auto session = session_of_.find(agent);
  auto pose = agent_pose_A(agent);
  if (session == session_of_.end() || !pose) return false;
  for (auto& [id, slot] : planners_) {
    auto T = slot.T_M_A.find(SegmentId{agent, session->second});
    if (T != slot.T_M_A.end()) return slot.planner->report_blocked(agent, (T->second * *pose).translation(), now_s);
  }
  return false;
}

std::optional<Eigen::Isometry3d> Server::agent_pose_A(AgentId agent) const {
  const AgentRecord* r = link_->registry().find(agent);
  if (r && r->has_pose) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(r->yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(r->x, r->y, r->z);
    return T;
  }
  auto seg = store_.current_segment(agent);
  if (!seg) return std::nullopt;
  const Segment* s = store_.segment(*seg);
  if (!s || s->keyframes.empty()) return std::nullopt;
  return s->keyframes.back().T_A_S;
}

void Server::send_waypoints_A(AgentId agent, const std::vector<Eigen::Vector3d>& waypoints_A, uint8_t flags) {
  protocol::Path path;
  path.flags = flags;
  auto s = session_of_.find(agent);
  path.session = s == session_of_.end() ? 0 : s->second;
  const size_t n = std::min({waypoints_A.size(), protocol::kMaxWaypoints, config_.max_path_waypoints});
  for (size_t i = 0; i < n; ++i) {
    path.waypoints[i].x = static_cast<float>(waypoints_A[i].x());
    path.waypoints[i].y = static_cast<float>(waypoints_A[i].y());
    path.waypoints[i].z = static_cast<float>(waypoints_A[i].z());
  }
  path.waypoint_count = static_cast<uint16_t>(n);
  if (n == 0) path.flags |= protocol::kPathFinal;
  link_->send_path(agent, path);
  ++stats_.paths_sent;
}

void Server::plan_and_send(double now_s, const std::vector<SubmapView>& submaps) {
  // Agents on a verification mission follow the merge engine's waypoints, not the explorer's.
  std::set<AgentId> verifying;
  if (merge_) {
    for (const auto& req : merge_->verification_requests()) {
      auto pose = agent_pose_A(req.agent);
      if (!pose) continue;
      verifying.insert(req.agent);
      // Send from the waypoint nearest to the agent onward: the request is re-sent every cycle.
      size_t start = 0;
      double best = 1e300;
      for (size_t i = 0; i < req.waypoints_A.size(); ++i) {
        const double d = (req.waypoints_A[i] - pose->translation()).norm();
        if (d < best) {
          best = d;
          start = i;
        }
      }
      std::vector<Eigen::Vector3d> rest(req.waypoints_A.begin() + static_cast<long>(start), req.waypoints_A.end());
      send_waypoints_A(req.agent, rest, protocol::kPathVerification);
    }
  }

  bool all_complete = !planners_.empty() && verifying.empty();
  bool all_done = all_complete;
  std::set<AgentId> judged;  // agents planned in a sub-map that gave a verdict this cycle
  for (const auto& sm : submaps) {
    auto slot_it = planners_.find(sm.id);
    if (slot_it == planners_.end()) continue;
    PlannerSlot& slot = slot_it->second;
    std::vector<AgentId> agents;
    for (const auto& [seg, T_M_A] : slot.T_M_A) {
      auto cur = session_of_.find(seg.agent);
      if (cur == session_of_.end() || cur->second != seg.session || verifying.count(seg.agent)) continue;
      const AgentRecord* rec = link_->registry().find(seg.agent);
      if (rec && !rec->online) continue;
      auto pose = agent_pose_A(seg.agent);
      if (!pose) continue;
      slot.planner->set_agent_pose(seg.agent, T_M_A * *pose);
      agents.push_back(seg.agent);
    }
    if (agents.empty()) {
      all_complete = false;  // nobody to plan for here (offline, no pose yet): no verdict on this sub-map
      continue;
    }
    const explore::PlanResult result = slot.planner->plan(now_s, agents, plan_mode_of(config_.strategy));
    stats_.plan_local_ms.push_back(result.local_ms);
    stats_.plan_global_ms.push_back(result.global_ms);
    if (!result.exploration_complete) all_complete = false;
    for (const auto& ap : result.agents) {
      judged.insert(ap.agent);
      if (ap.status != explore::AgentStatus::kDone) all_done = false;
      const Eigen::Isometry3d T_A_M =
          slot.T_M_A.at(SegmentId{ap.agent, session_of_[ap.agent]}).inverse();
      std::vector<Eigen::Vector3d> path_A;
      path_A.reserve(ap.path_M.size());
      for (const auto& p : ap.path_M) path_A.push_back(T_A_M * p);
      uint8_t flags = 0;
      if (ap.status == explore::AgentStatus::kReturning) flags |= protocol::kPathReturnHome;
      send_waypoints_A(ap.agent, path_A, flags);
    }
  }
  // Complete only when every agent that joined was planned in a sub-map that says so: an agent whose
  // keyframes have not arrived yet has a map of its own still to explore.
  for (const auto& [agent, session] : session_of_)
    if (!judged.count(agent)) all_complete = all_done = false;
  if (all_complete && !complete_time_s_) complete_time_s_ = now_s;
  all_done_ = all_complete && all_done;
}

int Server::submap_count() const { return static_cast<int>(current_submaps().size()); }

double Server::verification_distance_m() const {
  if (!merge_) return 0;
  double d = 0;
  for (const auto& c : merge_->candidates()) d += c.verify_distance_m;
  return d;
}

MergeCandidateCounts Server::merge_candidate_counts() const {
  MergeCandidateCounts counts;
  if (!merge_) return counts;
  for (const auto& c : merge_->candidates()) {
    ++counts.detected;
    if (c.state == merge::CandidateState::kMerged)
      ++counts.merged;
    else if (c.state == merge::CandidateState::kRejected)
      ++counts.rejected[merge::to_string(c.reason)];
    else
      ++counts.open;
  }
  return counts;
}

std::vector<Server::MapPoint> Server::largest_submap_points(double voxel_m) const {
  std::vector<MapPoint> out;
  const auto submaps = current_submaps();
  const SubmapView* largest = nullptr;
  for (const auto& sm : submaps)
    if (!largest || sm.T_M_A.size() > largest->T_M_A.size()) largest = &sm;
  if (!largest) return out;
  // One point per voxel keeps the file small and even.
  std::unordered_map<uint64_t, size_t> seen;
  auto key = [voxel_m](const Eigen::Vector3d& p) {
    auto q = [voxel_m](double v) { return static_cast<uint64_t>(static_cast<int64_t>(std::floor(v / voxel_m)) + (1 << 20)) & 0x1FFFFF; };
    return q(p.x()) | (q(p.y()) << 21) | (q(p.z()) << 42);
  };
  for (const auto& [seg, T_M_A] : largest->T_M_A) {
    const Segment* s = store_.segment(seg);
    if (!s) continue;
    for (const auto& k : s->keyframes) {
      const Eigen::Isometry3d T_M_S = T_M_A * k.T_A_S;
      for (const auto& p : k.points_S) {
        const Eigen::Vector3d q = T_M_S * p.cast<double>();
        if (seen.emplace(key(q), out.size()).second) out.push_back({q.cast<float>(), seg});
      }
    }
  }
  return out;
}

}  // namespace muitare::server
