// One keyframe's points as an ICP cloud in its agent's frame: the ICPs of a candidate (at detection, at the
// merge) and the refinement after the merge all build their clouds this way.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace muitare::server::merge {

// Appends T_A_S * q for every point q of points_S within max_range_m of its own sensor (far points are
// sparse and noisy: they would weigh the alignment towards the far field).
inline void append_points_in_frame(const Eigen::Isometry3d& T_A_S, const std::vector<Eigen::Vector3f>& points_S,
                                   double max_range_m, std::vector<Eigen::Vector3f>& out_A) {
  const float r2 = static_cast<float>(max_range_m * max_range_m);
  for (const auto& q : points_S) {
    if (q.squaredNorm() <= r2) out_A.push_back((T_A_S * q.cast<double>()).cast<float>());
  }
}

}  // namespace muitare::server::merge
