// The report of one exploration run (simulation or hardware-in-loop): summary.json, timeline.csv and
// explored_volume.png. Field names in summary.json are an interface scripts read: keep them.
// Ground-truth fields (merge errors, explored volume) are filled by whoever has ground truth
// (the simulator); the server alone leaves them null.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "server/report/stats.hpp"

namespace muitare::server {

struct MergeRecord {
  std::vector<int> agents;          // the agents whose sub-maps joined (node ids)
  double time_s = 0;                // simulated time of the merge
  std::optional<double> trans_err_m;   // |t| of T_true^-1 * T_est, metres (null without ground truth)
  std::optional<double> rot_err_deg;   // angle of the same, degrees
  bool wrong = false;               // error beyond the wrong-merge thresholds
  // The same against the true start poses (T_W_Aa^-1 T_W_Ab), which counts odometry drift as error;
  // trans_err_m / rot_err_deg / wrong are judged at the overlap when the judge could (merge_error.hpp).
  std::optional<double> trans_err_start_m;
  std::optional<double> rot_err_start_deg;
  std::string judged;               // "overlap", "start" or empty (no ground truth)
  double verification_distance_m = 0;  // distance driven verifying before this merge
};

struct TimelineRow {
  double t_s = 0;
  double explored_m3 = 0;
  int merges = 0;
  int submaps = 0;
  double bus_load_pct = 0;
  double keyframes = 0;
};

struct RunReport {
  std::string strategy;
  std::string world;
  int agents = 0;
  uint64_t seed = 0;
  double sim_time_s = 0;
  double wall_time_s = 0;
  std::optional<double> exploration_time_s;  // null if not finished
  std::optional<double> explored_volume_m3;
  std::optional<double> explorable_volume_m3;
  std::vector<MergeRecord> merges;
  int wrong_merges = 0;
  std::vector<double> bandwidth_kBps_per_agent;
  double bus_load_pct = 0;
  TimingSummary plan_local_ms;
  TimingSummary plan_global_ms;
  std::vector<double> distance_per_agent_m;
  double verification_distance_m = 0;
  std::string end_reason;            // "complete", "time cap", "stuck", "interrupted", ...
  nlohmann::json firmware;           // per-agent task timing and counters
  nlohmann::json extra;              // anything else worth keeping (faults, bus figures)
  std::vector<TimelineRow> timeline;
};

nlohmann::json to_json(const RunReport& report);
nlohmann::json to_json(const TimingSummary& timing);  // median, p99, max, mean, count

// Writes summary.json, timeline.csv and explored_volume.png into `dir` (created if needed).
// Returns the problems it met (empty when everything was written).
std::vector<std::string> write_run_report(const std::string& dir, const RunReport& report);

}  // namespace muitare::server
