// Gyro-aided heading (firmware/core/drive/gyro_heading.hpp) inside the drive odometry: the bias learnt at
// a standstill, a slipping skid-steer turn corrected by the gyro, straight driving left to the wheels, and
// hostile gyro values. Inputs go through the Attitude codec, so the message's 1e-4 rad/s steps are in.
#include "firmware/core/drive/drive_odometry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "shared/protocol/messages.hpp"

namespace muitare::firmware {
namespace {

constexpr float kDeg = fmath::kPi / 180.0f;

protocol::WheelOdometry wheel(float v, float w, uint16_t ms) {
  protocol::WheelOdometry m;
  m.forward_mps = v;
  m.yaw_rate_rps = w;
  m.stamp_ms = ms;
  return m;
}

// Through the codec: what the agent receives has the message's resolution.
protocol::Attitude attitude(float roll, float pitch, float gyro_z, uint16_t ms) {
  protocol::Attitude a;
  a.roll_rad = roll;
  a.pitch_rad = pitch;
  a.yaw_rate_rps = gyro_z;
  a.stamp_ms = ms;
  protocol::Attitude out;
  if (protocol::decode(protocol::encode(a, 0x41, 1), out) != Status::kOk) return a;  // NaN: not encodable
  return out;
}

// A base driven at 50 Hz: the true heading rate `w_true`, the wheels reporting `wheel_gain * w_true`
// (a skid-steer slips in turns: its wheels over- or under-state the turn), a gyro with `bias` and seeded
// white noise.
struct Base {
  DriveOdometry odo;
  uint16_t ms = 0;
  double true_yaw = 0;
  std::mt19937 rng{7};
  std::normal_distribution<float> noise{0.0f, 0.002f};
  float bias = 0;
  explicit Base(const DriveOdometryConfig& c = DriveOdometryConfig{}, float gyro_bias = 0) : odo(c), bias(gyro_bias) {
    odo.add(attitude(0, 0, bias, ms));
    odo.add(wheel(0, 0, ms));
  }
  void run(float v, float w_true, float wheel_gain, double seconds, float roll = 0, float pitch = 0) {
    for (int k = 0; k < static_cast<int>(seconds * 50); ++k) {
      ms = static_cast<uint16_t>(ms + 20);
      true_yaw += w_true * 0.02;
      // The gyro turns about the base's z: rate about gravity's z times cos(pitch) / cos(roll).
      const float gyro = w_true * std::cos(pitch) / std::cos(roll) + bias + noise(rng);
      odo.add(attitude(roll, pitch, gyro, ms));
      odo.add(wheel(v, w_true * wheel_gain, ms));
    }
  }
  double yaw_error_deg() const {
    return std::abs(std::remainder(static_cast<double>(odo.planar().yaw) - true_yaw, 2 * M_PI)) * 180 / M_PI;
  }
};

DriveOdometryConfig wheels_only() {
  DriveOdometryConfig c;
  c.gyro.enabled = false;
  return c;
}

TEST(GyroHeading, LearnsTheBiasWhileStandingStill) {
  Base b(DriveOdometryConfig{}, 0.01f);  // 0.57 deg/s
  EXPECT_FALSE(b.odo.heading().bias_known());
  b.run(0, 0, 1, 0.3);
  EXPECT_FALSE(b.odo.heading().bias_known());  // 0.3 s is below min_bias_standstill_s
  b.run(0, 0, 1, 2.0);
  EXPECT_TRUE(b.odo.heading().bias_known());
  EXPECT_NEAR(b.odo.heading().bias_rps(), 0.01f, 6e-4f);  // noise 0.002 over ~100 samples, 1e-4 steps
  EXPECT_EQ(b.odo.heading().counters().bias_samples, 115u);
  EXPECT_NEAR(b.odo.planar().yaw, 0.0f, 1e-6f);  // standing: the gyro does not turn the heading
}

// A skid-steer turn whose wheels report only 70 % of the turn: the wheels alone are 27 degrees off after a
// quarter turn; with the gyro (bias learnt first) within a degree.
TEST(GyroHeading, CorrectsASlippingTurn) {
  for (const bool aided : {false, true}) {
    Base b(aided ? DriveOdometryConfig{} : wheels_only(), 0.004f);
    b.run(0, 0, 1, 2.0);
    b.run(0.5f, 0.5f, 0.7f, 3.1416);  // a quarter turn at 0.5 rad/s
    b.run(1.0f, 0, 1, 10.0);          // then 10 m straight, wheels right again
    if (aided) {
      EXPECT_LT(b.yaw_error_deg(), 1.0);
      EXPECT_GT(b.odo.heading().counters().gyro_steps, 140u);  // the turn's 157 steps, most of them
      EXPECT_LT(b.odo.heading().counters().gyro_steps, 175u);  // straight: the wheels', but for noise
    } else {
      EXPECT_NEAR(b.yaw_error_deg(), 27.0, 0.5);
      EXPECT_EQ(b.odo.heading().counters().gyro_steps, 0u);
    }
  }
}

// Straight driving with a biased gyro: the wheels agree with the bias-corrected gyro, so the heading is
// theirs and the residual bias is not integrated (a blend would have drifted).
TEST(GyroHeading, StraightDrivingKeepsTheWheelsHeading) {
  Base b(DriveOdometryConfig{}, 0.015f);
  b.run(0, 0, 1, 1.0);
  b.run(1.2f, 0, 1, 60.0);
  EXPECT_LT(b.yaw_error_deg(), 0.2);
  const auto& c = b.odo.heading().counters();
  EXPECT_LT(c.gyro_steps, 30u);  // noise beyond 10 sigma of the 0.002 rad/s gyro noise: rare
  EXPECT_GT(c.wheel_steps, 3000u);
}

// Driving off at once: no bias estimate, the gyro (here biased by 3 deg/s) is not used at all.
TEST(GyroHeading, WithoutAStandstillTheWheelsAlone) {
  Base b(DriveOdometryConfig{}, 0.05f);
  b.run(1.0f, 0.2f, 1, 20.0);
  EXPECT_FALSE(b.odo.heading().bias_known());
  EXPECT_EQ(b.odo.heading().counters().gyro_steps, 0u);
  EXPECT_EQ(b.odo.heading().counters().no_gyro_steps, 1000u);
  EXPECT_LT(b.yaw_error_deg(), 0.05);
}

// On a banked turn the gyro sees the heading rate through the tilt; converted back it matches the truth.
TEST(GyroHeading, TiltedBaseConvertsTheBodyRate) {
  Base b(DriveOdometryConfig{}, 0.0f);
  b.run(0, 0, 1, 1.0, 12 * kDeg, -8 * kDeg);
  b.run(0.8f, 0.4f, 0.6f, 4.0, 12 * kDeg, -8 * kDeg);
  EXPECT_LT(b.yaw_error_deg(), 1.0);
  EXPECT_GT(b.odo.heading().counters().gyro_steps, 150u);
}

TEST(GyroHeading, HostileGyroValuesFallBackToTheWheels) {
  // NaN is not encodable: the agent never gets one from the codec; fed directly it is not used.
  {
    GyroHeading h;
    for (int k = 0; k < 50; ++k) h.heading_rate(0, 0, true, 0.001f, 0, 0, 0.02f);
    ASSERT_TRUE(h.bias_known());
    const float nan = std::numeric_limits<float>::quiet_NaN();
    EXPECT_EQ(h.heading_rate(1.0f, 0.3f, true, nan, 0, 0, 0.02f), 0.3f);
    EXPECT_EQ(h.heading_rate(1.0f, 0.3f, true, std::numeric_limits<float>::infinity(), 0, 0, 0.02f), 0.3f);
    EXPECT_EQ(h.counters().no_gyro_steps, 2u);
    // A stuck or saturated gyro: far off the wheels, implausible, counted.
    EXPECT_EQ(h.heading_rate(1.0f, 0.3f, true, 3.2f, 0, 0, 0.02f), 0.3f);
    EXPECT_EQ(h.counters().gyro_implausible, 1u);
    // Stale gyro (no fresh attitude): wheels.
    EXPECT_EQ(h.heading_rate(1.0f, 0.3f, false, 0.5f, 0, 0, 0.02f), 0.3f);
    // Pitch near vertical: the conversion is bounded, not infinite.
    const float r = h.heading_rate(1.0f, 0.0f, true, 0.05f, 0, 1.57f, 0.02f);
    EXPECT_TRUE(std::isfinite(r));
    EXPECT_LE(std::abs(r), 1.0f);
  }
  // Turned by hand while the wheels stand still (or a gyro fault): not learnt as a bias.
  {
    GyroHeading h;
    for (int k = 0; k < 100; ++k) h.heading_rate(0, 0, true, 0.4f, 0, 0, 0.02f);
    EXPECT_FALSE(h.bias_known());
    EXPECT_EQ(h.counters().bias_refused, 100u);
    EXPECT_EQ(h.counters().bias_samples, 0u);
  }
}

TEST(GyroHeading, DisabledIsTheWheelsAlone) {
  Base a(wheels_only(), 0.01f);
  a.run(0, 0, 1, 1.0);
  a.run(0.5f, 0.5f, 0.7f, 3.0);
  EXPECT_EQ(a.odo.heading().counters().gyro_steps, 0u);
  EXPECT_EQ(a.odo.heading().counters().bias_samples, 0u);
  EXPECT_NEAR(a.odo.planar().yaw, 0.5f * 0.7f * 3.0f, 1e-3f);
}

}  // namespace
}  // namespace muitare::firmware
