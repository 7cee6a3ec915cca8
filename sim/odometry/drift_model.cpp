#include "sim/odometry/drift_model.hpp"

#include <cmath>

namespace muitare::sim {

DriftModel::DriftModel(const OdometryDriftConfig& config, uint64_t seed) : config_(config), rng_(seed) {
  scale_ = 1.0 + config.scale_error_stddev * normal_(rng_);
}

void DriftModel::integrate(const Eigen::Isometry3d& T_prev_now) {
  const double ds = T_prev_now.translation().norm();
  distance_m_ += ds;
  Eigen::Isometry3d measured = T_prev_now;
  if (ds > 0) {
    // Random walks: variance per step proportional to the step length, so std grows with sqrt(distance).
    const double sd = std::sqrt(ds);
    const double tx = config_.translation_stddev_per_sqrt_m * sd * normal_(rng_);
    const double ty = config_.translation_stddev_per_sqrt_m * sd * normal_(rng_);
    const double yaw = config_.yaw_stddev_deg_per_sqrt_m * M_PI / 180.0 * sd * normal_(rng_);
    measured.translation() = T_prev_now.translation() * scale_ + Eigen::Vector3d(tx, ty, 0.0);
    measured.linear() = T_prev_now.linear() * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  }
  T_A_base_ = T_A_base_ * measured;
  // Keep the rotation orthonormal over long runs.
  T_A_base_.linear() = Eigen::Quaterniond(T_A_base_.rotation()).normalized().toRotationMatrix();
}

}  // namespace muitare::sim
