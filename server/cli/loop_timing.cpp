#include "server/cli/loop_timing.hpp"

#include <algorithm>

namespace muitare::server::cli {

void LoopTiming::record(double start_s, double wall_ms, double cpu_ms) {
  wall_ms_.push_back(static_cast<float>(wall_ms));
  wall_sum_ms_ += wall_ms;
  preempted_ms_ += std::max(0.0, wall_ms - cpu_ms);
  cpu_ms_max_ = std::max(cpu_ms_max_, cpu_ms);
  if (wall_ms > slowest_ms_) {
    slowest_ms_ = wall_ms;
    slowest_at_s_ = start_s;
  }
  if (wall_ms > 100) ++over_100_;
  if (wall_ms > 1000) ++over_1s_;
  if (last_start_s_ >= 0) {
    const double gap_ms = (start_s - last_start_s_) * 1e3;
    gap_ms_max_ = std::max(gap_ms_max_, gap_ms);
    if (gap_ms > 100) ++gaps_over_100_;
  }
  last_start_s_ = start_s;
}

LoopTimingSummary LoopTiming::summary(double run_wall_s) const {
  LoopTimingSummary s;
  s.steps = wall_ms_.size();
  if (wall_ms_.empty()) return s;
  std::vector<float> sorted = wall_ms_;
  std::sort(sorted.begin(), sorted.end());
  const auto at = [&](double q) { return static_cast<double>(sorted[static_cast<size_t>(q * (sorted.size() - 1))]); };
  s.step_wall_ms_p50 = at(0.5);
  s.step_wall_ms_p99 = at(0.99);
  s.step_wall_ms_max = sorted.back();
  s.step_cpu_ms_max = cpu_ms_max_;
  s.steps_over_100ms = over_100_;
  s.steps_over_1s = over_1s_;
  s.busy_share = run_wall_s > 0 ? wall_sum_ms_ * 1e-3 / run_wall_s : 0;
  s.preempted_s = preempted_ms_ * 1e-3;
  s.gap_ms_max = gap_ms_max_;
  s.gaps_over_100ms = gaps_over_100_;
  s.slowest_step_at_s = slowest_at_s_;
  return s;
}

nlohmann::json to_json(const LoopTimingSummary& s) {
  return {{"steps", s.steps},
          {"step_wall_ms_p50", s.step_wall_ms_p50},
          {"step_wall_ms_p99", s.step_wall_ms_p99},
          {"step_wall_ms_max", s.step_wall_ms_max},
          {"step_cpu_ms_max", s.step_cpu_ms_max},
          {"steps_over_100ms", s.steps_over_100ms},
          {"steps_over_1s", s.steps_over_1s},
          {"busy_share", s.busy_share},
          {"preempted_s", s.preempted_s},
          {"gap_ms_max", s.gap_ms_max},
          {"gaps_over_100ms", s.gaps_over_100ms},
          {"slowest_step_at_s", s.slowest_step_at_s}};
}

}  // namespace muitare::server::cli
