// How well the muitare-server process keeps up with real time: per Server::step() its wall time and
// its thread CPU time (a step whose wall time is far above its CPU time was preempted: the machine is
// loaded, not the server slow), and the gap between successive steps beyond the loop's own wait (the
// loop lag: how late the server reads frames that are waiting). Pure bookkeeping: times are passed in.
#pragma once

#include <cstdint>
#include <vector>

#include "nlohmann/json.hpp"

namespace muitare::server::cli {

struct LoopTimingSummary {
  uint64_t steps = 0;
  double step_wall_ms_p50 = 0, step_wall_ms_p99 = 0, step_wall_ms_max = 0;
  double step_cpu_ms_max = 0;
  uint64_t steps_over_100ms = 0;   // wall time of one step above 100 ms
  uint64_t steps_over_1s = 0;
  double busy_share = 0;           // sum of step wall time / run wall time
  double preempted_s = 0;          // sum over steps of (wall - cpu): time the server wanted the CPU and did not get it
  double gap_ms_max = 0;           // longest time between the starts of two successive steps
  uint64_t gaps_over_100ms = 0;
  double slowest_step_at_s = 0;    // server time of the longest step
};

class LoopTiming {
 public:
  // One step that began at server time start_s, took wall_ms on the wall clock and cpu_ms on this thread.
  void record(double start_s, double wall_ms, double cpu_ms);
  LoopTimingSummary summary(double run_wall_s) const;

 private:
  std::vector<float> wall_ms_;  // one per step; a 120 s run at up to 1 kHz is at most ~0.5 MB
  double cpu_ms_max_ = 0, wall_sum_ms_ = 0, preempted_ms_ = 0;
  double last_start_s_ = -1, gap_ms_max_ = 0, slowest_ms_ = -1, slowest_at_s_ = 0;
  uint64_t over_100_ = 0, over_1s_ = 0, gaps_over_100_ = 0;
};

nlohmann::json to_json(const LoopTimingSummary& s);

}  // namespace muitare::server::cli
