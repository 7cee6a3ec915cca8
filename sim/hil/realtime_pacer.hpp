// Paces fixed simulation steps to a wall clock (CLOCK_MONOTONIC in the hil loop; any clock in tests):
// step k is due at anchor + k * step. It never runs ahead; when the loop falls behind it runs steps back
// to back to catch up, and when it is more than max_lag behind it gives up that debt (re-anchors, counted)
// rather than bursting. The achieved factor (simulated / wall time) is measured per window, so the
// caller can say plainly when real time cannot be kept. No clock inside: times are arguments.
#pragma once

#include <cstdint>
#include <optional>

#include "shared/core/geometry.hpp"

namespace muitare::sim::hil {

class RealtimePacer {
 public:
  RealtimePacer(TimeUs step_us, TimeUs start_us, TimeUs max_lag_us = 250'000, TimeUs window_us = 5'000'000);

  // Call after each step, with the wall time the step finished. Returns when the next step is due
  // (at or before now_us: run it at once).
  TimeUs after_step(TimeUs now_us);
  // The achieved factor of the window that just ended (once per window), else nothing.
  std::optional<double> take_window_factor();
  // Simulated / wall seconds since the start.
  double total_factor(TimeUs now_us) const;
  uint64_t steps() const { return steps_; }
  uint64_t lag_resets() const { return lag_resets_; }  // times the loop was over max_lag behind
  TimeUs lag_us(TimeUs now_us) const { return now_us > due_us_ ? now_us - due_us_ : 0; }

 private:
  TimeUs step_us_, start_us_, max_lag_us_, window_us_;
  TimeUs anchor_us_;
  uint64_t steps_since_anchor_ = 0;
  TimeUs due_us_;
  uint64_t steps_ = 0;
  uint64_t lag_resets_ = 0;
  TimeUs window_start_us_;
  uint64_t window_steps_ = 0;
  std::optional<double> window_factor_;
};

}  // namespace muitare::sim::hil
