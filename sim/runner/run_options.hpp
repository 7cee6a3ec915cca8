// Everything a simulation run is made of: the scenario (world, robots, seed), the strategy under test,
// the bus, the firmware budget, faults to inject and where the report goes. One struct, every default.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "server/app/strategy.hpp"
#include "server/explore/explore_config.hpp"
#include "shared/bus/mem/fault_model.hpp"
#include "sim/runner/stuck_detector.hpp"
#include "sim/scenario_config.hpp"

namespace muitare::sim {

struct RebootFault {
  int robot = 0;       // 0-based robot index
  double time_s = 0;   // simulated time of the reboot (new session, new odometry origin)
};

// A bus-off period of the in-process bus: queued frames are dropped when it begins, sends fail during it.
struct BusOffFault {
  double start_s = 0;     // simulated time it begins
  double duration_s = 0;  // how long the bus stays off
};

// The names of the explorer's completion rules on the command line (--completion-rule) and in the
// report (extra.completion_rule): one table for both.
inline const char* completion_rule_name(explore::CompletionRule r) {
  return r == explore::CompletionRule::kTargetVisits ? "targets" : "cells";
}
inline std::optional<explore::CompletionRule> parse_completion_rule(const std::string& name) {
  for (const auto r : {explore::CompletionRule::kCellExhaustion, explore::CompletionRule::kTargetVisits})
    if (name == completion_rule_name(r)) return r;
  return std::nullopt;
}

struct RunOptions {
  ScenarioConfig scenario;
  server::Strategy strategy = server::Strategy::kMuiTare;
  bool oracle_merge = false;        // the server gets the true T_W_Ai (upper bound, integration tests)
  // The explorer's completion rule (docs/explore.md): the default cell exhaustion or the session-5
  // rule by targets and visits (opt-in: it completes as often, slower in rooms).
  explore::CompletionRule completion_rule = explore::CompletionRule::kCellExhaustion;
  std::string out_dir = "runs";     // the run writes out_dir/<name>/
  std::string name;                 // default: <world>-<strategy>-<N>-s<seed>
  double time_cap_s = 1800;         // simulated time after which the run ends unfinished
  double no_progress_limit_s = 300; // ... or after this long without explored-volume growth
  StuckConfig stuck;                // an agent still for stuck.after_s while not told to stop is stuck;
                                    // the run ends when every agent is stuck or done (and one is stuck)
  double linger_after_complete_s = 60;  // time given to agents to return once exploration is complete
  bool firmware_safety = true;      // the agents' safety layer (firmware SafetyConfig::enabled; --safety off)
  bool classic_can = false;         // classic CAN (8-byte frames, 1 Mbit/s) instead of CAN FD 1/5 Mbit/s
  double nominal_bitrate = 1e6;
  double data_bitrate = 5e6;
  uint32_t bandwidth_bytes_per_s = 40000;  // firmware keyframe budget per agent (token bucket)
  bool keyframe_stream = false;  // keyframes as stream frames, not ISO-TP chunks (CAN FD; --keyframe-transport)
  bus::FaultConfig faults;
  std::vector<RebootFault> reboots;
  std::vector<BusOffFault> bus_offs;
  // Probability per server -> agent path frame that one message byte arrives changed (a payload error
  // that escaped the CAN CRC; sim/runner/path_tap.hpp). The firmware must reject every such path.
  double path_corruption_probability = 0;
  bool progress = true;             // progress bar on stderr when it is a terminal
  bool write_candump = false;       // keep the CAN traffic as a candump log in the report folder (can.log; large)
  std::string candump_path;         // ... or in this file (non-empty: implies write_candump)
  bool write_map = true;            // map.ply / map.pcd
};

}  // namespace muitare::sim
