#include "server/cli/process_report.hpp"

#include <algorithm>
#include <set>
#include <utility>

#include "server/report/map_files.hpp"
#include "server/report/merge_error.hpp"

namespace muitare::server::cli {
namespace {

// The true pose of an agent session's frame A_i: where its robot stood when the server first heard
// that session (robots stand still until the server commands them, so the error is small).
std::optional<Eigen::Isometry3d> T_W_A_of(const GroundTruth& truth, const AgentWatch& watch, const SegmentId& s) {
  const auto it = watch.sessions().find({static_cast<int>(s.agent), static_cast<uint16_t>(s.session)});
  if (it == watch.sessions().end()) return std::nullopt;
  return T_W_B_at(truth, s.agent, it->second.first_heard_unix_s);
}

}  // namespace

std::vector<std::pair<SegmentId, Eigen::Isometry3d>> changed_odometry_poses(
    const AgentRegistry& registry, std::map<AgentId, std::array<double, 4>>& last_pose) {
  std::vector<std::pair<SegmentId, Eigen::Isometry3d>> out;
  for (const auto& [agent, r] : registry.agents()) {
    if (!r.has_pose) continue;
    const std::array<double, 4> p{r.x, r.y, r.z, r.yaw};
    auto [it, first] = last_pose.try_emplace(agent, p);
    if (!first && it->second == p) continue;
    it->second = p;
    Eigen::Isometry3d T_A_B = Eigen::Isometry3d::Identity();
    T_A_B.linear() = Eigen::AngleAxisd(r.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T_A_B.translation() = Eigen::Vector3d(r.x, r.y, r.z);
    out.emplace_back(SegmentId{agent, r.session}, T_A_B);
  }
  return out;
}

std::optional<Eigen::Isometry3d> keyframe_drift_frame(const PoseTrack& odometry, const GroundTruth& truth, int agent,
                                                      double t_s) {
  const auto traj = truth.trajectories.find(agent);
  if (traj == truth.trajectories.end() || traj->second.empty()) return std::nullopt;
  if (t_s < traj->second.front().t_unix_s - 1.0 || t_s > traj->second.back().t_unix_s + 1.0) return std::nullopt;
  std::vector<Eigen::Isometry3d> W;
  for (const auto& O : odometry.window(t_s, kDriftFrameWindowS))
    if (const auto G = T_W_B_at(truth, agent, O.t_s)) W.push_back(drift_frame(*G, O.T));
  if (W.empty())  // standing still for the whole window: no new pose came, the last one holds
    if (const auto O = odometry.nearest(t_s))
      if (const auto G = T_W_B_at(truth, agent, t_s)) W.push_back(drift_frame(*G, O->T));
  return median_drift_frame(W);
}

void MergeJudgeInputs::sample_odometry(const AgentRegistry& registry, double unix_s) {
  for (const auto& [segment, T_A_B] : changed_odometry_poses(registry, last_pose_)) odometry_[segment].add(unix_s, T_A_B);
}

void MergeJudgeInputs::stamp_keyframes(const KeyframeStore& store, double unix_s) {
  for (const SegmentId& id : store.segment_ids()) {
    const Segment* seg = store.segment(id);
    auto& arrivals = arrival_unix_s_[id];
    while (seg != nullptr && arrivals.size() < seg->keyframes.size()) arrivals.push_back(unix_s);
  }
}

std::vector<JudgedKeyframe> MergeJudgeInputs::keyframes(const KeyframeStore& store, const GroundTruth& truth,
                                                        const SegmentId& segment, double until_unix_s) const {
  std::vector<JudgedKeyframe> out;
  const Segment* seg = store.segment(segment);
  const auto arrivals = arrival_unix_s_.find(segment);
  const auto odometry = odometry_.find(segment);
  if (seg == nullptr || arrivals == arrival_unix_s_.end() || odometry == odometry_.end()) return out;
  for (size_t i = 0; i < seg->keyframes.size() && i < arrivals->second.size(); ++i) {
    const double t = arrivals->second[i];
    if (t > until_unix_s) break;
    if (const auto W = keyframe_drift_frame(odometry->second, truth, segment.agent, t))
      out.push_back({seg->keyframes[i].position_A(), *W});
  }
  return out;
}

RunReport build_process_report(const Server& server, const AgentWatch& watch, const TrafficCounters& traffic,
                               const ProcessRunInfo& info, const GroundTruth* truth,
                               const std::string& truth_problem) {
  RunReport rep;
  rep.strategy = info.strategy;
  rep.world = truth != nullptr && !truth->world.empty() ? truth->world : "hil";
  rep.seed = info.seed;
  rep.sim_time_s = info.duration_s;  // real time: the run's clock is the wall clock
  rep.wall_time_s = info.duration_s;
  rep.exploration_time_s = server.exploration_complete_time_s();
  rep.end_reason = info.end_reason;

  std::set<int> agents;
  for (const auto& [id, r] : server.link().registry().agents())
    if (r.heartbeats > 0) agents.insert(static_cast<int>(id));
  rep.agents = static_cast<int>(agents.size());

  for (const auto& m : server.merges()) {
    MergeRecord rec;
    rec.agents = {m.a.agent, m.b.agent};
    rec.time_s = m.time_s;
    rec.verification_distance_m = m.verification_distance_m;
    std::optional<Eigen::Isometry3d> T_true;
    if (truth != nullptr) {
      const auto ta = T_W_A_of(*truth, watch, m.a);
      const auto tb = T_W_A_of(*truth, watch, m.b);
      if (ta && tb) T_true = ta->inverse() * *tb;
    }
    std::vector<JudgedKeyframe> ka, kb;
    if (truth != nullptr) {
      const double until = info.unix_start_s + m.time_s;
      ka = info.judge_inputs.keyframes(server.keyframes(), *truth, m.a, until);
      kb = info.judge_inputs.keyframes(server.keyframes(), *truth, m.b, until);
    }
    add_merge(rep, std::move(rec), judge_merge(m.T_Aa_Ab, T_true, ka, kb));
  }

  const double secs = std::max(1e-9, info.duration_s);
  nlohmann::json per_agent = nlohmann::json::array();
  for (int a : agents) {
    rep.bandwidth_kBps_per_agent.push_back(static_cast<double>(traffic.payload_bytes_from[static_cast<size_t>(a)]) /
                                           secs / 1000.0);
    rep.distance_per_agent_m.push_back(truth != nullptr ? path_length_m(*truth, a) : 0.0);
    const AgentRecord* r = server.link().registry().find(static_cast<AgentId>(a));
    nlohmann::json sessions = nlohmann::json::array();
    for (const auto& [key, s] : watch.sessions())
      if (key.first == a) sessions.push_back({{"session", s.session}, {"first_heard_s", s.first_heard_server_s}});
    per_agent.push_back({{"node", a},
                         {"session", r != nullptr ? r->session : 0},
                         {"online_at_end", r != nullptr && r->online},
                         {"heartbeats", r != nullptr ? r->heartbeats : 0},
                         {"heartbeat_gaps", r != nullptr ? r->heartbeat_gaps : 0},
                         {"frames_seen", traffic.frames_from[static_cast<size_t>(a)]},
                         {"sessions", sessions}});
  }
  // The agents' own task timings live in their processes (each prints them); the server has its view.
  rep.firmware = {{"seen_by_server", per_agent}};
  rep.bus_load_pct = 100.0 * static_cast<double>(traffic.bus_ns) * 1e-9 / secs;
  rep.plan_local_ms = summarize(server.stats().plan_local_ms);
  rep.plan_global_ms = summarize(server.stats().plan_global_ms);
  rep.verification_distance_m = server.verification_distance_m();

  if (truth != nullptr) {
    rep.explorable_volume_m3 = truth->explorable_volume_m3;
    rep.explored_volume_m3 = explored_at(*truth, info.unix_start_s + info.duration_s);
  }
  for (const ProcessSample& s : info.samples) {
    TimelineRow row;
    row.t_s = s.t_s;
    row.explored_m3 = truth != nullptr ? explored_at(*truth, s.t_unix_s).value_or(0.0) : 0.0;
    row.merges = s.merges;
    row.submaps = s.submaps;
    row.bus_load_pct = s.bus_load_pct;
    row.keyframes = static_cast<double>(s.keyframes);
    rep.timeline.push_back(row);
  }

  const auto& link = server.link().counters();
  const auto& w = watch.counters();
  rep.extra = {{"mode", "process"},
               {"bus", info.bus},
               {"ground_truth", truth != nullptr ? nlohmann::json("read") : nlohmann::json(truth_problem)},
               {"keyframes_received", server.stats().keyframes},
               {"keyframes_rejected", server.stats().keyframes_rejected},
               {"paths_sent", link.paths_sent},
               {"link_frames_in", link.frames_in},
               {"link_frames_foreign", link.frames_foreign},
               {"link_decode_errors", link.decode_errors},
               {"link_unknown_sender", link.unknown_sender},
               {"isotp_failures", link.isotp_failures},
               {"frames_unknown_node", traffic.frames_unknown_node},
               {"frames_not_catalog", traffic.frames_not_catalog},
               {"agent_events", {{"joined", w.joined}, {"restarted", w.rebooted}, {"lost", w.lost}, {"returned", w.returned}}},
               {"bus_events", info.bus_events.is_null() ? nlohmann::json::object() : info.bus_events},
               {"merge_ms", to_json(summarize(server.stats().merge_ms))},
               {"merge_candidates", to_json(server.merge_candidate_counts())},
               {"server_loop", info.server_loop.is_null() ? nlohmann::json::object() : info.server_loop}};
  return rep;
}

std::vector<std::string> write_process_report(const std::string& dir, const RunReport& report, const Server& server) {
  std::vector<std::string> problems = write_run_report(dir, report);
  if (!problems.empty() && problems.front().rfind("cannot create", 0) == 0) return problems;
  std::vector<AgentMapPoint> points;
  for (const auto& mp : server.largest_submap_points(0.2)) points.push_back({mp.p, static_cast<int>(mp.segment.agent)});
  for (auto& p : write_map_files(dir, points)) problems.push_back(p);
  return problems;
}

}  // namespace muitare::server::cli
