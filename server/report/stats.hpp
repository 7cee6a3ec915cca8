// Order statistics for timing figures (planner runtimes, task timings): median, p99, max.
#pragma once

#include <cstddef>
#include <vector>

namespace muitare::server {

struct TimingSummary {
  size_t count = 0;
  double median = 0;
  double p99 = 0;
  double max = 0;
  double mean = 0;
};

// Nearest-rank percentiles over a copy of the samples; an empty input gives all zeros.
TimingSummary summarize(std::vector<double> samples);

}  // namespace muitare::server
