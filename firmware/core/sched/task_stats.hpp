// Execution-time statistics of one scheduled task. Ticks are those of the injected TickSource.
#pragma once

#include <cstdint>

#include "firmware/config.hpp"

namespace muitare::firmware {

struct TaskStats {
  uint32_t count = 0;       // runs
  uint32_t max_ticks = 0;   // longest run
  uint32_t overruns = 0;    // runs longer than the task's budget
  uint32_t late = 0;        // runs started a full period or more after they were due (periods skipped)
  uint64_t total_ticks = 0;
  // Histogram over log2-spaced buckets, 4 per octave; p99 is read from it (upper edge of its bucket).
  uint32_t histogram[config::kTimingBuckets] = {};

  void record(uint32_t ticks, uint32_t budget_ticks);
  uint32_t p99_ticks() const { return percentile_ticks(0.99f); }
  uint32_t percentile_ticks(float q) const;
  static uint32_t bucket_of(uint32_t ticks);
  static uint32_t bucket_upper(uint32_t bucket);
};

}  // namespace muitare::firmware
