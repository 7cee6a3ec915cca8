// Odometry with drift: integrates the true body-frame motion increments of one robot, corrupted by
// random walks whose variance grows with distance driven (translation per axis, yaw) and an optional
// constant scale error. Pure: increments in, pose out; its own seeded generator.
#pragma once

#include "sim/scenario_config.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <random>

namespace muitare::sim {

class DriftModel {
 public:
  DriftModel(const OdometryDriftConfig& config, uint64_t seed);

  // T_prev_now: true motion of the base between two samples, in the earlier base frame.
  void integrate(const Eigen::Isometry3d& T_prev_now);
  // Pose of the base in the robot's odometry frame A_i (identity at the start).
  const Eigen::Isometry3d& T_A_base() const { return T_A_base_; }
  double distance_m() const { return distance_m_; }

 private:
  OdometryDriftConfig config_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double scale_ = 1.0;
  double distance_m_ = 0;
  Eigen::Isometry3d T_A_base_ = Eigen::Isometry3d::Identity();
};

}  // namespace muitare::sim
