#include "tools/merge-replay/truth.hpp"

#include <nlohmann/json.hpp>

#include "server/cli/process_report.hpp"

namespace muitare::tools {

std::optional<ReplayTruth> parse_replay_truth(const std::string& text, std::string* error) {
  auto fail = [&](const std::string& why) -> std::optional<ReplayTruth> {
    if (error != nullptr) *error = why;
    return std::nullopt;
  };
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) return fail("not a JSON object");
  if (!j.contains("robots") || !j["robots"].is_array()) return fail("no robots array");
  ReplayTruth out;
  for (const auto& r : j["robots"]) {
    if (!r.is_object() || !r.contains("node") || !r["node"].is_number_integer() || !r.contains("start") ||
        !r["start"].is_object()) {
      return fail("a robot without node or start");
    }
    const auto& s = r["start"];
    for (const char* k : {"x", "y", "z", "yaw"}) {
      if (!s.contains(k) || !s[k].is_number()) return fail(std::string("start without a number '") + k + "'");
    }
    const int node = r["node"].get<int>();
    if (node < 1 || node > 255) return fail("node out of range");
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(s["yaw"].get<double>(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(s["x"].get<double>(), s["y"].get<double>(), s["z"].get<double>());
    if (!T.matrix().allFinite()) return fail("non-finite start");
    out.T_W_A[static_cast<server::AgentId>(node)] = T;
  }
  std::string why_not;
  if (auto g = server::cli::parse_ground_truth(text, &why_not); g && !g->trajectories.empty()) {
    bool any = false;
    for (const auto& [node, traj] : g->trajectories) any = any || !traj.empty();
    if (any) out.trajectories = std::move(g);
  }
  return out;
}

namespace {

// The segment's keyframes, each with its drift frame W (server::cli::keyframe_drift_frame).
std::vector<server::JudgedKeyframe> judged_keyframes(const ReplayResult& replay, const server::cli::GroundTruth& truth,
                                                     const server::SegmentId& s, double until_log_s) {
  std::vector<server::JudgedKeyframe> out;
  const auto times = replay.segment_times.find(s);
  if (times == replay.segment_times.end()) return out;
  for (const auto& [t, p_A] : times->second.keyframes) {
    if (t > until_log_s) break;
    if (const auto W = server::cli::keyframe_drift_frame(times->second.odometry, truth, s.agent, t))
      out.push_back({p_A, *W});
  }
  return out;
}

}  // namespace

server::MergeJudgement judge_replayed(const ReplayResult& replay, const ReplayTruth& truth, const server::SegmentId& a,
                                      const server::SegmentId& b, const Eigen::Isometry3d& T_Aa_Ab,
                                      double until_log_s) {
  std::optional<Eigen::Isometry3d> T_start;
  const auto ta = truth.T_W_A.find(a.agent);
  const auto tb = truth.T_W_A.find(b.agent);
  // The start poses are of each agent's first session (a replay of a log with reboots is judged as before).
  if (ta != truth.T_W_A.end() && tb != truth.T_W_A.end())
    T_start = ta->second.inverse() * tb->second;
  std::vector<server::JudgedKeyframe> ka, kb;
  if (truth.trajectories) {
    ka = judged_keyframes(replay, *truth.trajectories, a, until_log_s);
    kb = judged_keyframes(replay, *truth.trajectories, b, until_log_s);
  }
  return server::judge_merge(T_Aa_Ab, T_start, ka, kb);
}

}  // namespace muitare::tools
