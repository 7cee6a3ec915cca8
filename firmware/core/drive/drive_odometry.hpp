// The pose of the base in the agent frame A_i from the drive node's two messages: WheelOdometry (how far
// the wheels went, the heading rate) and Attitude (roll and pitch from the drive board's IMU). Dead
// reckoning in 3D: each step's wheel distance goes along the pitched heading, so on a ramp z grows with
// -sin(pitch) times the distance and x, y with cos(pitch); roll and pitch go into the pose's rotation,
// so keyframes on slopes are posed as they sit. A_i is gravity-aligned (z up), its origin and heading
// are the base's where the integration started; roll and pitch are absolute (the IMU sees gravity),
// only x, y, z and yaw drift.
//
// Rotation convention (REP-103, the Attitude message's): R_A_B = Rz(yaw) * Ry(pitch) * Rx(roll),
// positive pitch = nose down. Heading comes from the wheels (their yaw rate is the rate of the heading
// about gravity's z), aided by the message's gyro rate where the two disagree (wheel slip) once the
// gyro's bias was learnt at a standstill: GyroHeading (gyro_heading.hpp) chooses per step.
//
// An attitude older than max_attitude_age_ms at an odometry step (an IMU that went quiet) is not used:
// that step is planar (roll = pitch = 0) and counted, so a dead IMU degrades to the old planar
// odometry rather than freezing a stale tilt into the path. Integrates over the drive's own stamps
// (uint16 ms, wrapping): a lost frame costs accuracy, not time; a gap over max_gap_ms is not
// integrated across. Midpoint heading and midpoint pitch per step (second order). No heap, single
// precision, the firmware's own trigonometry (bit-identical on host and MCU).
#pragma once

#include <cstdint>

#include "firmware/core/drive/gyro_heading.hpp"
#include "firmware/core/fw_math.hpp"
#include "shared/core/geometry.hpp"
#include "shared/protocol/messages.hpp"

namespace muitare::firmware {

struct DriveOdometryConfig {
  uint16_t max_gap_ms = 500;           // odometry gap not integrated across (a drive reboot, an outage)
  uint16_t max_attitude_age_ms = 200;  // an attitude older than this at an odometry step is not used
  GyroHeadingConfig gyro;              // gyro-aided heading (gyro.enabled = false: the wheels' alone)
};

struct DriveOdometryCounters {
  uint32_t odometry_steps = 0;    // WheelOdometry increments integrated
  uint32_t tilted_steps = 0;      // ... of which with a fresh attitude (3D)
  uint32_t planar_steps = 0;      // ... of which without one (no IMU, or it went quiet): planar
  uint32_t odometry_rejected = 0; // non-finite speeds
  uint32_t odometry_gaps = 0;     // stamp gaps over max_gap_ms (or repeated stamps): not integrated
  uint32_t attitudes = 0;         // Attitude messages accepted
  uint32_t attitude_rejected = 0; // non-finite or outside +-pi (roll) / +-pi/2 (pitch)
};

class DriveOdometry {
 public:
  explicit DriveOdometry(const DriveOdometryConfig& config = DriveOdometryConfig{})
      : config_(config), heading_(config.gyro) {}

  // The latest attitude; used by the next odometry steps while fresh.
  void add(const protocol::Attitude& m) {
    if (!fmath::is_finite(m.roll_rad) || !fmath::is_finite(m.pitch_rad) || fmath::abs(m.roll_rad) > fmath::kPi ||
        fmath::abs(m.pitch_rad) > fmath::kHalfPi) {
      ++counters_.attitude_rejected;
      return;
    }
    have_attitude_ = true;
    roll_ = m.roll_rad;
    pitch_ = m.pitch_rad;
    gyro_z_ = m.yaw_rate_rps;  // checked (finite) where used
    attitude_ms_ = m.stamp_ms;
    ++counters_.attitudes;
  }

  // Returns true when the pose advanced (the first message only sets the time origin).
  bool add(const protocol::WheelOdometry& m) {
    if (!fmath::is_finite(m.forward_mps) || !fmath::is_finite(m.yaw_rate_rps)) {
      ++counters_.odometry_rejected;
      return false;
    }
    const bool tilted = attitude_fresh(m.stamp_ms);
    const float pitch_now = tilted ? pitch_ : 0.0f;
    if (!have_odometry_) {
      have_odometry_ = true;
      last_ms_ = m.stamp_ms;
      last_pitch_ = pitch_now;
      return false;
    }
    const uint16_t dt_ms = static_cast<uint16_t>(m.stamp_ms - last_ms_);
    last_ms_ = m.stamp_ms;
    if (dt_ms == 0 || dt_ms > config_.max_gap_ms) {
      ++counters_.odometry_gaps;
      last_pitch_ = pitch_now;
      return false;
    }
    const float dt = static_cast<float>(dt_ms) * 0.001f;
    const float rate = heading_.heading_rate(m.forward_mps, m.yaw_rate_rps, tilted, gyro_z_, roll_, pitch_, dt);
    const float heading_mid = yaw_ + 0.5f * rate * dt;
    const float pitch_mid = 0.5f * (last_pitch_ + pitch_now);
    float sh, ch, sp, cp;
    fmath::sincos(heading_mid, sh, ch);
    fmath::sincos(pitch_mid, sp, cp);
    const float d = m.forward_mps * dt;  // along the base's x axis
    x_ += d * cp * ch;
    y_ += d * cp * sh;
    z_ -= d * sp;  // positive pitch is nose down
    yaw_ = fmath::wrap_pi(yaw_ + rate * dt);
    last_pitch_ = pitch_now;
    ++counters_.odometry_steps;
    if (tilted) {
      ++counters_.tilted_steps;
      roll_used_ = roll_;
      pitch_used_ = pitch_;
    } else {
      ++counters_.planar_steps;
      roll_used_ = 0.0f;
      pitch_used_ = 0.0f;
    }
    return true;
  }

  // Pose of the base in A_i: position from the integration, rotation Rz(yaw) Ry(pitch) Rx(roll) with
  // the attitude of the last step (identity tilt when that step was planar).
  Pose3f T_A_B() const {
    Pose3f p;
    p.t = Vec3f{x_, y_, z_};
    float sy, cy, sp, cp, sr, cr;
    fmath::sincos(0.5f * yaw_, sy, cy);
    fmath::sincos(0.5f * pitch_used_, sp, cp);
    fmath::sincos(0.5f * roll_used_, sr, cr);
    // q = qz(yaw) * qy(pitch) * qx(roll), Hamilton, w first.
    p.q = Quatf{cy * cp * cr + sy * sp * sr, cy * cp * sr - sy * sp * cr, cy * sp * cr + sy * cp * sr,
                sy * cp * cr - cy * sp * sr};
    return p;
  }
  Pose2f planar() const { return Pose2f{x_, y_, yaw_}; }
  float z() const { return z_; }
  float roll() const { return roll_used_; }
  float pitch() const { return pitch_used_; }
  const DriveOdometryCounters& counters() const { return counters_; }
  const GyroHeading& heading() const { return heading_; }

 private:
  // The latest attitude is fresh at odometry stamp `ms` when it is at most max_attitude_age_ms older
  // (or newer: the drive sends both with the same stamp, in either order).
  bool attitude_fresh(uint16_t ms) const {
    if (!have_attitude_) return false;
    const int16_t age = static_cast<int16_t>(static_cast<uint16_t>(ms - attitude_ms_));
    return age <= static_cast<int32_t>(config_.max_attitude_age_ms) &&
           age >= -static_cast<int32_t>(config_.max_attitude_age_ms);
  }

  DriveOdometryConfig config_;
  bool have_odometry_ = false, have_attitude_ = false;
  uint16_t last_ms_ = 0, attitude_ms_ = 0;
  float x_ = 0, y_ = 0, z_ = 0, yaw_ = 0;
  float roll_ = 0, pitch_ = 0;            // latest attitude received
  float gyro_z_ = 0;                      // its gyro rate about the base's z
  float roll_used_ = 0, pitch_used_ = 0;  // attitude of the last integrated step (the pose's tilt)
  float last_pitch_ = 0;                  // pitch at the previous odometry stamp (midpoint rule)
  DriveOdometryCounters counters_;
  GyroHeading heading_;
};

}  // namespace muitare::firmware
