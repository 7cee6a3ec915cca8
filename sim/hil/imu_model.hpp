// The IMU on a robot's drive controller board, played by the simulator: an AHRS that reports the base's
// roll and pitch against gravity (bounded error: a constant per-robot bias, from mounting misalignment
// and accelerometer offset, plus white noise) and the raw gyro rate about the base's z (a constant
// bias plus white noise). Pure: true poses in, a measurement out; its own seeded generator, so a
// scenario seed gives the same noise on every run.
//
// Default magnitudes are a calibrated consumer MEMS AHRS's (e.g. BNO085 / ICM-20948 class): static
// roll/pitch accuracy of a few tenths of a degree, gyro bias about 0.05 deg/s after turn-on calibration.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include <Eigen/Geometry>

namespace muitare::sim::hil {

struct ImuConfig {
  double tilt_bias_stddev_rad = 0.2 * M_PI / 180.0;    // per axis, drawn once per robot
  double tilt_noise_stddev_rad = 0.1 * M_PI / 180.0;   // per axis, per sample
  double gyro_bias_stddev_rps = 0.05 * M_PI / 180.0;   // drawn once per robot
  double gyro_noise_stddev_rps = 0.002;                // per sample
};

// What the IMU reports (radians, radians per second; REP-103 ZYX: positive pitch = nose down).
struct ImuSample {
  double roll = 0, pitch = 0;  // gravity-referenced attitude of the base
  double gyro_z = 0;           // angular rate about z of the base
};

// The true roll and pitch of R_W_B (W gravity-aligned, z up) in the ZYX convention, and the yaw.
void roll_pitch_yaw(const Eigen::Matrix3d& R_W_B, double& roll, double& pitch, double& yaw);

class ImuModel {
 public:
  ImuModel(const ImuConfig& config, uint64_t seed);

  // T_W_B_prev, T_W_B: the true base pose one step (dt_s) ago and now.
  ImuSample measure(const Eigen::Isometry3d& T_W_B_prev, const Eigen::Isometry3d& T_W_B, double dt_s);

  double roll_bias() const { return roll_bias_; }
  double pitch_bias() const { return pitch_bias_; }
  double gyro_bias() const { return gyro_bias_; }

 private:
  ImuConfig config_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double roll_bias_ = 0, pitch_bias_ = 0, gyro_bias_ = 0;
};

}  // namespace muitare::sim::hil
