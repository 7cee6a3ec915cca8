#include "server/merge/transform_checks.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace muitare::server::merge {

double tilt_rad(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d z = T.linear() * Eigen::Vector3d::UnitZ();
  return std::acos(std::clamp(z.z() / std::max(z.norm(), 1e-12), -1.0, 1.0));
}

double horizontal_observability(const Eigen::Matrix<double, 6, 6>& information) {
  if (!information.allFinite()) return 0;
  const Eigen::Matrix2d Hxy = information.block<2, 2>(3, 3);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(Hxy, Eigen::EigenvaluesOnly);
  const Eigen::Vector2d ev = es.eigenvalues();  // ascending
  if (!(ev(1) > 0)) return 0;
  return std::max(0.0, ev(0)) / ev(1);
}

double height_spread_m(const std::vector<Eigen::Isometry3d>& pair_T) {
  if (pair_T.empty()) return 0;
  std::vector<double> z;
  for (const auto& T : pair_T) z.push_back(T.translation().z());
  std::vector<double> sorted = z;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double median = sorted[sorted.size() / 2];
  double spread = 0;
  for (double v : z) spread = std::max(spread, std::abs(v - median));
  return spread;
}

}  // namespace muitare::server::merge
