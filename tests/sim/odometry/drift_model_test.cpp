// Drift statistics match the configuration: std of the yaw and position errors after D metres is
// sigma * sqrt(D), over many seeded robots.
#include "sim/odometry/drift_model.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace muitare::sim {
namespace {

struct Errors {
  double yaw_std, lateral_std, along_std;
};

Errors run(const OdometryDriftConfig& cfg, int robots, double distance, double step) {
  double s_yaw = 0, s_lat = 0, s_along = 0;
  Eigen::Isometry3d inc = Eigen::Isometry3d::Identity();
  inc.translation() = Eigen::Vector3d(step, 0, 0);
  const int steps = static_cast<int>(std::lround(distance / step));
  for (int r = 0; r < robots; ++r) {
    DriftModel m(cfg, 1000 + r);
    for (int k = 0; k < steps; ++k) m.integrate(inc);
    const Eigen::Isometry3d& T = m.T_A_base();
    const double yaw = std::atan2(T.linear()(1, 0), T.linear()(0, 0));
    s_yaw += yaw * yaw;
    s_lat += T.translation().y() * T.translation().y();
    s_along += (T.translation().x() - distance) * (T.translation().x() - distance);
  }
  return {std::sqrt(s_yaw / robots), std::sqrt(s_lat / robots), std::sqrt(s_along / robots)};
}

TEST(DriftModel, YawRandomWalkGrowsWithSqrtDistance) {
  OdometryDriftConfig cfg;
  cfg.translation_stddev_per_sqrt_m = 0;
  cfg.yaw_stddev_deg_per_sqrt_m = 0.2;
  const Errors e = run(cfg, 400, 100.0, 0.05);
  const double expected = 0.2 * M_PI / 180.0 * std::sqrt(100.0);
  EXPECT_NEAR(e.yaw_std, expected, 0.12 * expected);  // 400 samples: std of the std estimate ~3.5%
}

TEST(DriftModel, TranslationRandomWalkGrowsWithSqrtDistance) {
  OdometryDriftConfig cfg;
  cfg.translation_stddev_per_sqrt_m = 0.02;
  cfg.yaw_stddev_deg_per_sqrt_m = 0;
  const Errors e = run(cfg, 400, 64.0, 0.05);
  const double expected = 0.02 * std::sqrt(64.0);
  EXPECT_NEAR(e.lateral_std, expected, 0.12 * expected);
  EXPECT_NEAR(e.along_std, expected, 0.12 * expected);
}

TEST(DriftModel, ZeroDriftIsExact) {
  OdometryDriftConfig cfg;
  cfg.translation_stddev_per_sqrt_m = 0;
  cfg.yaw_stddev_deg_per_sqrt_m = 0;
  const Errors e = run(cfg, 3, 10.0, 0.01);
  EXPECT_LT(e.yaw_std, 1e-12);
  EXPECT_LT(e.lateral_std, 1e-9);
  EXPECT_LT(e.along_std, 1e-9);
}

TEST(DriftModel, ScaleErrorIsConstantPerRobot) {
  OdometryDriftConfig cfg;
  cfg.translation_stddev_per_sqrt_m = 0;
  cfg.yaw_stddev_deg_per_sqrt_m = 0;
  cfg.scale_error_stddev = 0.01;
  DriftModel m(cfg, 7);
  Eigen::Isometry3d inc = Eigen::Isometry3d::Identity();
  inc.translation() = Eigen::Vector3d(0.1, 0, 0);
  for (int k = 0; k < 100; ++k) m.integrate(inc);
  const double scale10 = m.T_A_base().translation().x() / 10.0;
  for (int k = 0; k < 100; ++k) m.integrate(inc);
  EXPECT_NEAR(m.T_A_base().translation().x() / 20.0, scale10, 1e-12);
  EXPECT_NE(scale10, 1.0);
  EXPECT_NEAR(m.distance_m(), 20.0, 1e-9);
}

TEST(DriftModel, NoMotionNoDrift) {
  DriftModel m(OdometryDriftConfig{}, 3);
  for (int k = 0; k < 1000; ++k) m.integrate(Eigen::Isometry3d::Identity());
  EXPECT_TRUE(m.T_A_base().isApprox(Eigen::Isometry3d::Identity()));
}

}  // namespace
}  // namespace muitare::sim
