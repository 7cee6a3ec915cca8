// The drive odometry (firmware/core/drive/drive_odometry.hpp) on constructed inputs: a ramp, a banked
// turn, an IMU that goes quiet, hostile values, and the quaternion against Eigen's.
#include "firmware/core/drive/drive_odometry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <Eigen/Geometry>

#include "shared/protocol/messages.hpp"

namespace muitare::firmware {
namespace {

protocol::WheelOdometry wheel(float v, float w, uint16_t ms) {
  protocol::WheelOdometry m;
  m.forward_mps = v;
  m.yaw_rate_rps = w;
  m.stamp_ms = ms;
  return m;
}
protocol::Attitude attitude(float roll, float pitch, uint16_t ms) {
  protocol::Attitude a;
  a.roll_rad = roll;
  a.pitch_rad = pitch;
  a.stamp_ms = ms;
  return a;
}

Eigen::Quaterniond eigen(const Quatf& q) { return Eigen::Quaterniond(q.w, q.x, q.y, q.z); }

// Drives `seconds` at v along a constant attitude, 50 Hz, both messages with the same stamp.
void drive(DriveOdometry& o, float v, float w, float roll, float pitch, uint16_t& ms, double seconds) {
  for (int k = 0; k < static_cast<int>(seconds * 50); ++k) {
    ms = static_cast<uint16_t>(ms + 20);
    o.add(attitude(roll, pitch, ms));
    o.add(wheel(v, w, ms));
  }
}

TEST(DriveOdometry, RampRaisesZWithSinPitch) {
  for (const float pitch_deg : {-15.0f, -5.0f, 0.0f, 8.0f}) {
    DriveOdometry o;
    const float pitch = pitch_deg * fmath::kPi / 180.0f;
    uint16_t ms = 65000;  // wraps during the run
    o.add(attitude(0, pitch, ms));
    o.add(wheel(0, 0, ms));
    drive(o, 1.0f, 0.0f, 0.0f, pitch, ms, 10.0);  // 10 m along the ramp
    const Pose3f p = o.T_A_B();
    EXPECT_NEAR(p.t.z, -10.0 * std::sin(pitch), 2e-3) << pitch_deg;  // nose up (negative pitch) climbs
    EXPECT_NEAR(p.t.x, 10.0 * std::cos(pitch), 2e-3) << pitch_deg;
    EXPECT_NEAR(p.t.y, 0.0, 1e-4);
    const Eigen::Quaterniond want(Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()));
    EXPECT_LT(eigen(p.q).angularDistance(want), 1e-4) << pitch_deg;
    EXPECT_EQ(o.counters().tilted_steps, 500u);
    EXPECT_EQ(o.counters().planar_steps, 0u);
  }
}

// Up a 10-degree ramp and down it again: z comes back to zero, the travelled ground distance is kept.
TEST(DriveOdometry, UpAndDownReturnsToTheStartHeight) {
  DriveOdometry o;
  uint16_t ms = 0;
  o.add(wheel(0, 0, ms));
  const float a = 10.0f * fmath::kPi / 180.0f;
  drive(o, 1.0f, 0.0f, 0.0f, -a, ms, 5.0);
  EXPECT_NEAR(o.z(), 5.0 * std::sin(a), 2e-3);
  drive(o, 1.0f, 0.0f, 0.0f, a, ms, 5.0);
  EXPECT_NEAR(o.z(), 0.0, 0.02);  // one midpoint step at each change of slope
  EXPECT_NEAR(o.planar().x, 10.0 * std::cos(a), 0.02);
}

// A circle on a banked plane: the heading comes from the wheels, the rotation is Rz(yaw) Ry Rx.
TEST(DriveOdometry, RotationIsYawPitchRollInZyxOrder) {
  DriveOdometry o;
  uint16_t ms = 0;
  o.add(wheel(0, 0, ms));
  const float roll = 0.12f, pitch = -0.07f;
  drive(o, 0.5f, 0.3f, roll, pitch, ms, 3.0);
  const Pose3f p = o.T_A_B();
  const double yaw = o.planar().yaw;
  EXPECT_NEAR(yaw, 0.9, 1e-4);
  const Eigen::Quaterniond want = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  EXPECT_LT(eigen(p.q).angularDistance(want), 2e-5);
  EXPECT_NEAR(eigen(p.q).norm(), 1.0, 1e-5);
}

// Without an attitude (an old drive, a dead IMU) the odometry is the planar integrator's; an attitude
// that stopped coming is not frozen into the path once it is older than max_attitude_age_ms.
TEST(DriveOdometry, StaleOrMissingAttitudeFallsBackToPlanar) {
  DriveOdometry planar;
  uint16_t ms = 0;
  planar.add(wheel(0, 0, ms));
  for (int k = 0; k < 100; ++k) planar.add(wheel(1.0f, 0.1f, ms = static_cast<uint16_t>(ms + 20)));
  EXPECT_EQ(planar.z(), 0.0f);
  EXPECT_EQ(planar.counters().planar_steps, 100u);
  const Pose3f p = planar.T_A_B();
  EXPECT_NEAR(std::atan2(2 * p.q.w * p.q.z, 1 - 2 * p.q.z * p.q.z), 0.2, 1e-4);
  EXPECT_NEAR(p.q.x, 0.0f, 1e-7f);

  DriveOdometry o;
  ms = 0;
  o.add(attitude(0, -0.2f, ms));
  o.add(wheel(0, 0, ms));
  drive(o, 1.0f, 0.0f, 0.0f, -0.2f, ms, 1.0);
  const float z1 = o.z();
  EXPECT_GT(z1, 0.19f);
  // The IMU goes quiet: 0.2 s more on the old attitude, then planar.
  for (int k = 0; k < 50; ++k) o.add(wheel(1.0f, 0.0f, ms = static_cast<uint16_t>(ms + 20)));
  EXPECT_NEAR(o.z(), z1 + 0.2 * std::sin(0.2) + 0.5 * 0.02 * std::sin(0.2), 1e-3);  // the last half-step averages
  EXPECT_EQ(o.pitch(), 0.0f);
  EXPECT_EQ(o.counters().planar_steps, 40u);
  // It comes back: tilted again.
  drive(o, 1.0f, 0.0f, 0.0f, -0.2f, ms, 0.1);
  EXPECT_NEAR(o.pitch(), -0.2f, 1e-6f);
}

TEST(DriveOdometry, HostileValuesAreCountedAndIgnored) {
  DriveOdometry o;
  uint16_t ms = 0;
  o.add(wheel(0, 0, ms));
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  o.add(attitude(nan, 0, 20));
  o.add(attitude(0, inf, 20));
  o.add(attitude(4.0f, 0, 20));   // beyond pi
  o.add(attitude(0, -1.6f, 20));  // beyond pi/2
  EXPECT_EQ(o.counters().attitude_rejected, 4u);
  EXPECT_EQ(o.counters().attitudes, 0u);
  EXPECT_FALSE(o.add(wheel(nan, 0, 20)));
  EXPECT_FALSE(o.add(wheel(1, inf, 20)));
  EXPECT_EQ(o.counters().odometry_rejected, 2u);
  EXPECT_TRUE(o.add(wheel(1, 0, 20)));
  EXPECT_FALSE(o.add(wheel(1, 0, 20))) << "a repeated stamp integrates nothing";
  EXPECT_FALSE(o.add(wheel(1, 0, 1020))) << "a gap over 500 ms is not integrated across";
  EXPECT_EQ(o.counters().odometry_gaps, 2u);
  EXPECT_TRUE(o.add(wheel(1, 0, 1040)));
  EXPECT_NEAR(o.planar().x, 0.04f, 1e-6f);
  // An attitude far from the odometry's stamp (another clock, a replay) is not fresh.
  o.add(attitude(0, -0.3f, 30000));
  EXPECT_TRUE(o.add(wheel(1, 0, 1060)));
  EXPECT_EQ(o.pitch(), 0.0f);
  EXPECT_EQ(o.z(), 0.0f);
}

// Through the wire: the frames a drive sends, decoded, give the same pose as the values (1e-4 rad).
TEST(DriveOdometry, ThroughTheCodec) {
  DriveOdometry direct, wire;
  uint16_t ms = 0;
  for (int k = 0; k < 500; ++k) {
    ms = static_cast<uint16_t>(ms + 20);
    const float pitch = -0.15f * std::sin(0.01f * static_cast<float>(k)), roll = 0.05f;
    const protocol::Attitude a = attitude(roll, pitch, ms);
    const protocol::WheelOdometry w = wheel(1.2f, 0.05f, ms);
    direct.add(a);
    direct.add(w);
    protocol::Attitude ad;
    protocol::WheelOdometry wd;
    ASSERT_EQ(protocol::decode(protocol::encode(a, 0x41, 1), ad), Status::kOk);
    ASSERT_EQ(protocol::decode(protocol::encode(w, 0x41, 1), wd), Status::kOk);
    wire.add(ad);
    wire.add(wd);
  }
  EXPECT_NEAR(wire.z(), direct.z(), 2e-3);
  EXPECT_GT(direct.z(), 0.2f);  // 0.26 m up the wave
  EXPECT_NEAR(wire.planar().x, direct.planar().x, 2e-3);
}

}  // namespace
}  // namespace muitare::firmware
