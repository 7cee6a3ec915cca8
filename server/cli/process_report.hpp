// The report of a muitare-server process run: the same RunReport (summary.json, timeline.csv,
// explored_volume.png, map.ply, map.pcd) a simulation run writes, built from what the server saw
// and, when the simulator's ground-truth file is given, from the truth (explored volume, merge errors,
// distances). Times in the report are seconds since the server started.
#pragma once

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "server/app/server.hpp"
#include "server/cli/agent_watch.hpp"
#include "server/cli/ground_truth.hpp"
#include "server/cli/metered_port.hpp"
#include "server/report/merge_error.hpp"
#include "server/report/run_report.hpp"

namespace muitare::server::cli {

// One timeline sample taken while running (explored volume is filled from the truth at the end).
struct ProcessSample {
  double t_s = 0;       // server time
  double t_unix_s = 0;  // the same instant on CLOCK_REALTIME
  int merges = 0;
  int submaps = 0;
  double bus_load_pct = 0;
  uint64_t keyframes = 0;
};

// What the report needs to judge merges at their overlap (server/report/merge_error.hpp) once the
// truth is read at the end: each agent session's odometry pose over time and each keyframe's arrival,
// both on CLOCK_REALTIME (the ground truth's clock). Memory: one sample per 0.2 s per session (capped)
// and one time per stored keyframe.
class MergeJudgeInputs {
 public:
  // Call after every server step: records each agent's OdometryPose when a new one came, at this time
  // (the loop steps every few milliseconds: the time is its arrival's, to a step).
  void sample_odometry(const AgentRegistry& registry, double unix_s);
  // Call at the loop's watch period: stamps the keyframes stored since the last call with this time.
  void stamp_keyframes(const KeyframeStore& store, double unix_s);
  // The segment's keyframes that had arrived by until_unix_s, each with its drift frame
  // W = G(t) O(t)^-1: the median over the odometry samples within kDriftFrameWindowS of its arrival,
  // G the truth at each sample's time. Keyframes whose time the truth does not cover are left out.
  std::vector<JudgedKeyframe> keyframes(const KeyframeStore& store, const GroundTruth& truth, const SegmentId& segment,
                                        double until_unix_s) const;

 private:
  std::map<SegmentId, PoseTrack> odometry_;                  // T_A_B as reported, t on CLOCK_REALTIME
  std::map<AgentId, std::array<double, 4>> last_pose_;       // x, y, z, yaw of the latest sample
  std::map<SegmentId, std::vector<double>> arrival_unix_s_;  // by keyframe position in the segment
};

// A keyframe's drift frame W = G O^-1 at time t: the median over the odometry samples within
// kDriftFrameWindowS of t (G the truth at each sample's time), or, when none came in the window (standing
// still: the last pose holds), the nearest sample with G at t. nullopt when the truth does not cover t
// (more than 1 s beyond its trajectory's ends: another clock) or nothing pairs.
std::optional<Eigen::Isometry3d> keyframe_drift_frame(const PoseTrack& odometry, const GroundTruth& truth, int agent,
                                                      double t_s);

// The agents whose OdometryPose changed since the last call (`last_pose`: x, y, z, yaw per agent, updated
// here), each as its session's segment and its T_A_B: what a judge samples into its PoseTracks.
std::vector<std::pair<SegmentId, Eigen::Isometry3d>> changed_odometry_poses(
    const AgentRegistry& registry, std::map<AgentId, std::array<double, 4>>& last_pose);

struct ProcessRunInfo {
  std::string strategy;
  std::string bus;
  uint64_t seed = 1;
  double duration_s = 0;    // server time at the stop
  double unix_start_s = 0;  // CLOCK_REALTIME when server time was 0
  std::string end_reason;   // "interrupted", "duration", ...
  std::vector<ProcessSample> samples;
  nlohmann::json bus_events;  // reconnects and the like, as the process counted them
  nlohmann::json server_loop;  // LoopTimingSummary: how the loop kept up with real time
  MergeJudgeInputs judge_inputs;  // filled while running (update() at the watch period)
};

// `truth` may be null (no --ground-truth, or unreadable: `truth_problem` says why, kept in the report).
RunReport build_process_report(const Server& server, const AgentWatch& watch, const TrafficCounters& traffic,
                               const ProcessRunInfo& info, const GroundTruth* truth,
                               const std::string& truth_problem);

// Writes the report and the merged map into `dir`; returns the problems met (empty: all written).
std::vector<std::string> write_process_report(const std::string& dir, const RunReport& report, const Server& server);

}  // namespace muitare::server::cli
