// The robots' drives with their IMU on sloped ground, lock-step on a MemBus: the agent's 3D drive
// odometry (the firmware's DriveOdometry, fed the WheelOdometry and Attitude frames exactly as
// muitare-agent's SplitPort feeds it) tracks the true pose in height and attitude, which the planar
// odometry of earlier sessions could not (z = 0, no roll or pitch). A keyframe takes the latest
// odometry pose at the end of its scan, so this is the keyframes' pose error.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>

#include "firmware/core/drive/drive_odometry.hpp"
#include "shared/bus/mem/mem_bus.hpp"
#include "shared/protocol/messages.hpp"
#include "sim/hil/imu_model.hpp"
#include "sim/hil/simulated_hardware.hpp"

namespace muitare::sim::hil {
namespace {

struct NoLidar : LidarOutput {
  void emit(int, const LidarChunk&, uint64_t) override {}
  LidarOutputCounters counters(int) const override { return {}; }
};

struct Tracking {
  double max_true_dz = 0;         // largest height change from the start (truth)
  double max_z_error = 0;         // |z fused - z true| over the run
  double max_planar_z_error = 0;  // the planar integrator's (z = 0)
  double max_tilt_error_deg = 0;  // angle between the fused and the true gravity direction in the base
  double max_true_tilt_deg = 0;
  double distance_m = 0;
  uint32_t tilted_steps = 0, planar_steps = 0;
};

// Drives robot 0 of campus-patch (rolling ground) along a wide weave for `seconds`, with and without
// the IMU, and compares the agent-side poses against the truth at every odometry frame.
Tracking drive_campus(uint64_t seed, double seconds, bool imu) {
  ScenarioConfig cfg;
  cfg.world = "campus-patch";
  cfg.robots = 1;
  cfg.seed = seed;
  cfg.parallel_lidar = false;
  cfg.lidar.horizontal_resolution_deg = 6.0;  // the lidar is not under test: keep the run cheap
  Simulation sim(cfg);
  bus::MemBus bus;
  auto agent_port = bus.attach();
  auto drive_port = bus.attach();
  DriveBus drives(*drive_port, 1, DriveNodeConfig{});
  NoLidar lidar;
  SimulatedHardware hw(sim, drives, lidar, imu);
  firmware::DriveOdometry fused;
  firmware::DriveOdometry planar;  // never given an attitude: planar
  Tracking r;
  bool started = false;
  Eigen::Isometry3d T_W_start = Eigen::Isometry3d::Identity();  // gravity-aligned start frame (yaw only)
  Eigen::Vector3d last_W = Eigen::Vector3d::Zero();

  const TimeUs settle_us = 1'000'000, end_us = settle_us + static_cast<TimeUs>(seconds * 1e6);
  while (sim.sim_time_us() < end_us) {
    const TimeUs now = sim.sim_time_us();
    if (now >= settle_us && now % 20'000 == 0) {  // the agent's 50 Hz control: a weave at 1.2 m/s
      protocol::VelocityCommand m;
      m.forward_mps = 1.2f;
      m.yaw_rate_rps = static_cast<float>(0.25 * std::sin(2 * M_PI * static_cast<double>(now) * 1e-6 / 20.0));
      m.timeout_ms = 100;
      agent_port->send(protocol::encode(m, 1, protocol::drive_node_of(1)), 0);
    }
    bus.advance_to(now);
    drives.poll(now, 64);
    hw.step(0);
    bus.advance_to(sim.sim_time_us());
    can::Frame f;
    while (agent_port->receive(f, nullptr) == can::ReceiveResult::kFrame) {
      protocol::CanId id;
      if (protocol::decode_id(f, id) != Status::kOk || id.src != protocol::drive_node_of(1)) continue;
      protocol::Attitude a;
      if (id.type == protocol::MsgType::kAttitude && protocol::decode(f, a) == Status::kOk && started) fused.add(a);
      protocol::WheelOdometry w;
      if (id.type != protocol::MsgType::kWheelOdometry || protocol::decode(f, w) != Status::kOk) continue;
      const Eigen::Isometry3d T_W_B = sim.T_W_base(0);
      if (!started) {
        if (sim.sim_time_us() < settle_us) continue;
        // The agent starts integrating here (a robot standing still): its A_i is this pose, gravity-aligned.
        started = true;
        double roll, pitch, yaw;
        roll_pitch_yaw(T_W_B.linear(), roll, pitch, yaw);
        T_W_start.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        T_W_start.translation() = T_W_B.translation();
        last_W = T_W_B.translation();
      }
      fused.add(w);
      planar.add(w);
      const Eigen::Isometry3d T_A_B_true = T_W_start.inverse() * T_W_B;
      const Pose3f p = fused.T_A_B();
      r.distance_m += (T_W_B.translation() - last_W).norm();
      last_W = T_W_B.translation();
      const double z_true = T_A_B_true.translation().z();
      r.max_true_dz = std::max(r.max_true_dz, std::abs(z_true));
      r.max_z_error = std::max(r.max_z_error, std::abs(p.t.z - z_true));
      r.max_planar_z_error = std::max(r.max_planar_z_error, std::abs(planar.T_A_B().t.z - z_true));
      // Tilt: gravity's direction in the base frame, fused vs true (yaw drift does not enter).
      const Eigen::Quaterniond q(p.q.w, p.q.x, p.q.y, p.q.z);
      const Eigen::Vector3d g_fused = q.conjugate() * Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d g_true = T_W_B.linear().transpose() * Eigen::Vector3d::UnitZ();
      const double err = std::acos(std::clamp(g_fused.normalized().dot(g_true), -1.0, 1.0)) * 180 / M_PI;
      const double tilt = std::acos(std::clamp(g_true.z(), -1.0, 1.0)) * 180 / M_PI;
      if (fused.counters().odometry_steps > 5) r.max_tilt_error_deg = std::max(r.max_tilt_error_deg, err);
      r.max_true_tilt_deg = std::max(r.max_true_tilt_deg, tilt);
    }
  }
  r.tilted_steps = fused.counters().tilted_steps;
  r.planar_steps = fused.counters().planar_steps;
  return r;
}

TEST(AttitudeHil, DriveOdometryTracksHeightAndTiltOnCampusGround) {
  // Seeds whose start is on rolling ground with room to drive (seeds 1-8 measured: docs/hil.md).
  for (uint64_t seed : {2u, 4u}) {
    const Tracking r = drive_campus(seed, 40.0, true);
    std::printf("seed %lu: %.1f m driven, true height change up to %.2f m, tilt up to %.1f deg; z error %.3f m "
                "(planar %.3f m), tilt error %.2f deg\n",
                static_cast<unsigned long>(seed), r.distance_m, r.max_true_dz, r.max_true_tilt_deg, r.max_z_error,
                r.max_planar_z_error, r.max_tilt_error_deg);
    ASSERT_GT(r.distance_m, 20.0) << "the robot must have driven (not stuck)";
    ASSERT_GT(r.max_true_dz, 0.3) << "the ground must vary for this test to mean anything";
    EXPECT_EQ(r.planar_steps, 0u);
    EXPECT_GT(r.tilted_steps, 1900u) << "50 Hz for 40 s";
    // z drifts with the IMU's pitch bias (0.2 deg per axis, 1 sigma): 2 sigma is 0.7 cm per metre.
    EXPECT_LT(r.max_z_error, 0.1 + 0.007 * r.distance_m) << "seed " << seed;
    EXPECT_GT(r.max_planar_z_error, 0.3) << "planar odometry does not see the slope";
    EXPECT_LT(r.max_tilt_error_deg, 1.2) << "IMU bias 0.2 deg, noise 0.1 deg per axis";
  }
}

// Without the IMU the drives send no Attitude: the agent's odometry is planar, as before.
TEST(AttitudeHil, WithoutImuTheOdometryIsPlanar) {
  const Tracking r = drive_campus(5, 10.0, false);
  EXPECT_EQ(r.tilted_steps, 0u);
  EXPECT_GT(r.planar_steps, 450u);
}

}  // namespace
}  // namespace muitare::sim::hil
