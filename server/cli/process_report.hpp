// The report of a muitare-server process run: the same RunReport (summary.json, timeline.csv,
// explored_volume.png, map.ply, map.pcd) a simulation run writes, built from what the server saw
// and, when the simulator's ground-truth file is given, from the truth (explored volume, merge errors,
// distances). Times in the report are seconds since the server started.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "server/app/server.hpp"
#include "server/cli/agent_watch.hpp"
#include "server/cli/ground_truth.hpp"
#include "server/cli/metered_port.hpp"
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
};

// `truth` may be null (no --ground-truth, or unreadable: `truth_problem` says why, kept in the report).
RunReport build_process_report(const Server& server, const AgentWatch& watch, const TrafficCounters& traffic,
                               const ProcessRunInfo& info, const GroundTruth* truth,
                               const std::string& truth_problem);

// Writes the report and the merged map into `dir`; returns the problems met (empty: all written).
std::vector<std::string> write_process_report(const std::string& dir, const RunReport& report, const Server& server);

}  // namespace muitare::server::cli
