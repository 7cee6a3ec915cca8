// The paper's three formulas, as plain functions (values in, value out).
#pragma once

#include <algorithm>
#include <cmath>

namespace muitare::server::merge {

// Eq. 1: w_ij = exp(-(||F_i - F_j||^2 + C_w) / (2 L_ij^2 + eps)) for i != j (w_ii = 0 is the caller's
// business: the engine never connects a segment to itself). descriptor_sq_sum = ||F_i - F_j||^2.
inline double inner_connection(double descriptor_sq_sum, int overlap_length, double C_w, double eps) {
  const double L = overlap_length;
  return std::exp(-(descriptor_sq_sum + C_w) / (2.0 * L * L + eps));
}

// Eq. 2: dist = C_w (1/ln w_t - 1/ln w_thresh), the distance still to travel to reach w_thresh.
// Returns 0 when w_t >= w_thresh; w values must be in (0, 1).
inline double travel_estimate(double w_t, double w_thresh, double C_w) {
  if (w_t >= w_thresh) return 0.0;
  const double wt = std::clamp(w_t, 1e-300, 1.0 - 1e-12);
  const double wh = std::clamp(w_thresh, 1e-300, 1.0 - 1e-12);
  return C_w * (1.0 / std::log(wt) - 1.0 / std::log(wh));
}

// Eq. 3: G(i, j, t) = (w_t - w_t0 + C_eps) / (|t - t0| + eps).
inline double verification_gain(double w_t, double w_t0, double t, double t0, double C_eps, double eps) {
  return (w_t - w_t0 + C_eps) / (std::abs(t - t0) + eps);
}

}  // namespace muitare::server::merge
