#include "server/explore/world/grid_alignment.hpp"

#include <cmath>
#include <vector>

namespace muitare::explore {

namespace {
constexpr double kBinM = 0.2;        // histogram bin of the rotated coordinates
constexpr double kMaxRangeM = 20.0;  // farther points are sparse and noisy
constexpr int kBins = static_cast<int>(2 * kMaxRangeM / kBinM) + 1;
constexpr int kYawSteps = 90;        // 1 degree
}  // namespace

std::optional<double> dominant_wall_yaw(const Eigen::Isometry3d& T_M_S, std::span<const Eigen::Vector3f> points_S,
                                        int min_points) {
  if (!T_M_S.matrix().allFinite()) return std::nullopt;
  // Wall points around the sensor, relative to it in M (xy only).
  std::vector<Eigen::Vector2d> xy;
  for (const Eigen::Vector3f& pS : points_S) {
    if (!pS.allFinite()) continue;
    const Eigen::Vector3d d = T_M_S.linear() * pS.cast<double>();
    const double r = d.head<2>().norm();
    if (r < 1.0 || r > kMaxRangeM || d.z() < -0.5 || d.z() > 1.0) continue;
    xy.push_back(d.head<2>());
  }
  if (static_cast<int>(xy.size()) < min_points) return std::nullopt;
  std::vector<int> hu(kBins), hv(kBins);
  double best_score = -1, best_yaw = 0;
  for (int k = 0; k < kYawSteps; ++k) {
    const double yaw = k * (M_PI / 2) / kYawSteps;
    const double c = std::cos(yaw), s = std::sin(yaw);
    std::fill(hu.begin(), hu.end(), 0);
    std::fill(hv.begin(), hv.end(), 0);
    for (const Eigen::Vector2d& p : xy) {
      // Coordinates along and across the direction yaw.
      const double u = c * p.x() + s * p.y(), v = -s * p.x() + c * p.y();
      ++hu[static_cast<int>((u + kMaxRangeM) / kBinM)];
      ++hv[static_cast<int>((v + kMaxRangeM) / kBinM)];
    }
    double score = 0;
    for (int b = 0; b < kBins; ++b) score += double(hu[b]) * hu[b] + double(hv[b]) * hv[b];
    if (score > best_score) {
      best_score = score;
      best_yaw = yaw;
    }
  }
  return best_yaw;
}

}  // namespace muitare::explore
