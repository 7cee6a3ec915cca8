// Gyro-aided heading for the drive odometry: which heading rate to integrate at one odometry step, the
// wheels' or the drive board's gyro's, and the gyro's bias learnt while the base stands still.
//
// The rule is gyrodometry (Borenstein and Feng, "Gyrodometry: a new method for combining data from gyros
// and odometry in mobile robots", ICRA 1996): the wheels' heading rate is used unless the bias-corrected
// gyro disagrees with it by more than disagreement_rps, then the gyro's for that step. Why not a fixed
// blend: the wheels' heading is good while they do not slip (in the simulator always; on a real base
// driving straight), and a blend would integrate the gyro's residual bias all the time; the disagreement
// test uses the gyro only where the wheels are wrong (a skid-steer turn, a wheel spinning on loose ground),
// so the residual bias costs only during those steps.
//
// Bias: while the wheels report standstill (forward and yaw rate below the standstill limits), the gyro
// can only be reading its bias, so it is averaged (exponential, bias_time_constant_s). The gyro is used
// only once it has been averaged over at least min_bias_standstill_s; before that (an agent that drove
// off at once) the heading is the wheels' alone. A standstill reading above max_bias_rps is not a bias
// (the base turned by hand, a fault): not learnt, counted. The gyro rate is about the base's z; the
// heading rate about gravity's z is r cos(roll) / cos(pitch) (ZYX Euler rates without the pitch-rate term,
// which the drive board does not send).
//
// Pure (values in, rate out), no heap, single precision: the firmware's embedded rules.
#pragma once

#include <cstdint>

#include "firmware/core/fw_math.hpp"

namespace muitare::firmware {

struct GyroHeadingConfig {
  bool enabled = true;
  // Above the gyro's noise per 20 ms sample (about 0.002 rad/s for a consumer MEMS part), the
  // quantization of the Attitude message (1e-4 rad/s) and the simulator's wheel-rate noise per step
  // (0.007 rad/s at 1.2 m/s): 3 sigma of their difference.
  float disagreement_rps = 0.02f;
  // A disagreement this large is a broken gyro (stuck, saturated) rather than slipping wheels.
  float max_disagreement_rps = 1.0f;
  float standstill_mps = 0.005f;  // the wheels' speed below this ...
  float standstill_rps = 0.002f;  // ... and their yaw rate below this: standing still
  float bias_time_constant_s = 2.0f;
  float min_bias_standstill_s = 0.5f;
  float max_bias_rps = 0.05f;  // about 3 deg/s: a consumer gyro's worst turn-on bias
};

struct GyroHeadingCounters {
  uint32_t wheel_steps = 0;        // heading rate from the wheels
  uint32_t gyro_steps = 0;         // ... from the gyro (they disagreed)
  uint32_t gyro_implausible = 0;   // disagreement above max_disagreement_rps: wheels used
  uint32_t no_gyro_steps = 0;      // no fresh gyro, or no bias estimate yet: wheels used
  uint32_t bias_samples = 0;       // standstill samples averaged into the bias
  uint32_t bias_refused = 0;       // standstill samples above max_bias_rps
};

class GyroHeading {
 public:
  explicit GyroHeading(const GyroHeadingConfig& config = GyroHeadingConfig{}) : config_(config) {}

  // The heading rate (about gravity's z, rad/s) to integrate over a step of dt_s. wheel_*: the drive's
  // WheelOdometry; gyro_fresh: an Attitude of this step is at hand, with its gyro rate about the base's
  // z and its roll and pitch.
  float heading_rate(float wheel_forward_mps, float wheel_rate_rps, bool gyro_fresh, float gyro_z_rps, float roll,
                     float pitch, float dt_s) {
    const bool standing = fmath::abs(wheel_forward_mps) < config_.standstill_mps &&
                          fmath::abs(wheel_rate_rps) < config_.standstill_rps;
    if (!config_.enabled || !gyro_fresh || !fmath::is_finite(gyro_z_rps)) {
      ++counters_.no_gyro_steps;
      return wheel_rate_rps;
    }
    if (standing) {
      learn_bias(gyro_z_rps, dt_s);
      ++counters_.wheel_steps;  // standing: the heading does not change, whatever the gyro reads
      return wheel_rate_rps;
    }
    if (standstill_s_ < config_.min_bias_standstill_s) {
      ++counters_.no_gyro_steps;
      return wheel_rate_rps;
    }
    const float cp = fmath::cos(pitch);
    const float gyro_heading_rps = (gyro_z_rps - bias_rps_) * fmath::cos(roll) / (cp > 0.1f ? cp : 0.1f);
    const float disagreement = fmath::abs(gyro_heading_rps - wheel_rate_rps);
    if (disagreement > config_.max_disagreement_rps) {
      ++counters_.gyro_implausible;
      return wheel_rate_rps;
    }
    if (disagreement > config_.disagreement_rps) {
      ++counters_.gyro_steps;
      return gyro_heading_rps;
    }
    ++counters_.wheel_steps;
    return wheel_rate_rps;
  }

  float bias_rps() const { return bias_rps_; }
  bool bias_known() const { return standstill_s_ >= config_.min_bias_standstill_s; }
  const GyroHeadingCounters& counters() const { return counters_; }

 private:
  void learn_bias(float gyro_z_rps, float dt_s) {
    if (fmath::abs(gyro_z_rps) > config_.max_bias_rps) {
      ++counters_.bias_refused;
      return;
    }
    if (counters_.bias_samples == 0) {
      bias_rps_ = gyro_z_rps;
    } else {
      // Running mean until the time constant is reached, exponential after it (a bias that wanders with
      // temperature is followed, the first samples are not over-weighted).
      const float span = fmath::min(standstill_s_ + dt_s, config_.bias_time_constant_s);
      const float alpha = span > 0.0f ? fmath::clamp(dt_s / span, 0.0f, 1.0f) : 1.0f;
      bias_rps_ += alpha * (gyro_z_rps - bias_rps_);
    }
    standstill_s_ = fmath::min(standstill_s_ + dt_s, 3600.0f);
    ++counters_.bias_samples;
  }

  GyroHeadingConfig config_;
  float bias_rps_ = 0.0f;
  float standstill_s_ = 0.0f;  // standstill time averaged so far (capped at an hour)
  GyroHeadingCounters counters_;
};

}  // namespace muitare::firmware
