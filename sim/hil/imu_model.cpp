#include "sim/hil/imu_model.hpp"

#include <algorithm>
#include <cmath>

namespace muitare::sim::hil {

void roll_pitch_yaw(const Eigen::Matrix3d& R, double& roll, double& pitch, double& yaw) {
  pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  roll = std::atan2(R(2, 1), R(2, 2));
  yaw = std::atan2(R(1, 0), R(0, 0));
}

ImuModel::ImuModel(const ImuConfig& config, uint64_t seed) : config_(config), rng_(seed) {
  roll_bias_ = config_.tilt_bias_stddev_rad * normal_(rng_);
  pitch_bias_ = config_.tilt_bias_stddev_rad * normal_(rng_);
  gyro_bias_ = config_.gyro_bias_stddev_rps * normal_(rng_);
}

ImuSample ImuModel::measure(const Eigen::Isometry3d& T_W_B_prev, const Eigen::Isometry3d& T_W_B, double dt_s) {
  ImuSample s;
  double yaw = 0;
  roll_pitch_yaw(T_W_B.linear(), s.roll, s.pitch, yaw);
  s.roll += roll_bias_ + config_.tilt_noise_stddev_rad * normal_(rng_);
  s.pitch += pitch_bias_ + config_.tilt_noise_stddev_rad * normal_(rng_);
  s.pitch = std::clamp(s.pitch, -M_PI / 2, M_PI / 2);
  s.roll = std::remainder(s.roll, 2 * M_PI);
  // Body rate about the base's z over the step: the rotation R_prev^T R_now as an angle-axis.
  const Eigen::AngleAxisd d(T_W_B_prev.linear().transpose() * T_W_B.linear());
  const double rate_z = dt_s > 0 ? d.angle() * d.axis().z() / dt_s : 0.0;
  s.gyro_z = rate_z + gyro_bias_ + config_.gyro_noise_stddev_rps * normal_(rng_);
  return s;
}

}  // namespace muitare::sim::hil
