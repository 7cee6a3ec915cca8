#include "sim/hil/realtime_pacer.hpp"

namespace muitare::sim::hil {

RealtimePacer::RealtimePacer(TimeUs step_us, TimeUs start_us, TimeUs max_lag_us, TimeUs window_us)
    : step_us_(step_us),
      start_us_(start_us),
      max_lag_us_(max_lag_us),
      window_us_(window_us),
      anchor_us_(start_us),
      due_us_(start_us),
      window_start_us_(start_us) {}

TimeUs RealtimePacer::after_step(TimeUs now_us) {
  ++steps_;
  ++window_steps_;
  ++steps_since_anchor_;
  due_us_ = anchor_us_ + steps_since_anchor_ * step_us_;
  if (now_us > due_us_ + max_lag_us_) {
    anchor_us_ = now_us;
    steps_since_anchor_ = 0;
    due_us_ = now_us;
    ++lag_resets_;
  }
  if (now_us >= window_start_us_ + window_us_) {
    window_factor_ = static_cast<double>(window_steps_ * step_us_) / static_cast<double>(now_us - window_start_us_);
    window_start_us_ = now_us;
    window_steps_ = 0;
  }
  return due_us_;
}

std::optional<double> RealtimePacer::take_window_factor() {
  std::optional<double> f = window_factor_;
  window_factor_.reset();
  return f;
}

double RealtimePacer::total_factor(TimeUs now_us) const {
  if (now_us <= start_us_) return 0.0;
  return static_cast<double>(steps_ * step_us_) / static_cast<double>(now_us - start_us_);
}

}  // namespace muitare::sim::hil
