// The drive nodes and the simulator together on an in-process MemBus, lock-step: an agent's velocity
// commands move the simulated vehicle, the WheelOdometry it gets back integrates (with the firmware's
// own integrator) to the simulator's odometry, the drive stops the vehicle when the commands stop.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "firmware/core/drive/drive_odometry.hpp"
#include "shared/bus/mem/mem_bus.hpp"
#include "shared/protocol/messages.hpp"
#include "sim/hil/simulated_hardware.hpp"

namespace muitare::sim::hil {
namespace {

struct CountingLidar : LidarOutput {
  void emit(int robot, const LidarChunk& chunk, uint64_t) override {
    ++chunks[robot];
    points += chunk.points.size();
  }
  LidarOutputCounters counters(int) const override { return {}; }
  int chunks[2] = {0, 0};
  size_t points = 0;
};

TEST(SimulatedHardware, CommandsMoveTheVehicleAndOdometryComesBack) {
  ScenarioConfig cfg;
  cfg.world = "rooms";
  cfg.robots = 2;
  cfg.seed = 3;
  cfg.parallel_lidar = false;
  Simulation sim(cfg);
  bus::MemBus bus;
  auto agent_port = bus.attach();
  auto drive_port = bus.attach();
  DriveBus drives(*drive_port, 2, DriveNodeConfig{});
  CountingLidar lidar;
  SimulatedHardware hw(sim, drives, lidar);
  firmware::DriveOdometry integrator;  // never given an attitude: planar
  bool integrate = false;  // the agent starts integrating once the vehicles settled on their skids
  int odometry_frames = 0, status_frames = 0;
  protocol::DriveStatus last_status;

  auto run_for = [&](double seconds, bool command) {
    const TimeUs end = sim.sim_time_us() + static_cast<TimeUs>(seconds * 1e6);
    while (sim.sim_time_us() < end) {
      const TimeUs now = sim.sim_time_us();
      if (command && now % 20'000 == 0) {  // the agent's 50 Hz control task
        protocol::VelocityCommand m;
        m.forward_mps = 0.5f;
        m.yaw_rate_rps = 0.2f;
        m.timeout_ms = 100;
        ASSERT_EQ(agent_port->send(protocol::encode(m, 1, protocol::drive_node_of(1)), 0), can::SendResult::kSent);
      }
      bus.advance_to(now);
      drives.poll(now, 64);
      hw.step(0);
      bus.advance_to(sim.sim_time_us());
      can::Frame f;
      while (agent_port->receive(f, nullptr) == can::ReceiveResult::kFrame) {
        const protocol::CanId id = protocol::parse_id(can::raw_id(f));
        if (id.dst != 1 || id.src != protocol::drive_node_of(1)) continue;
        protocol::WheelOdometry w;
        if (protocol::decode(f, w) == Status::kOk && integrate) {
          integrator.add(w);
          ++odometry_frames;
        }
        if (protocol::decode(f, last_status) == Status::kOk) ++status_frames;
      }
    }
  };

  // At first the chassis settles onto its skids (a few cm of sliding); the robots stand still until
  // commanded, as in a hil run where the agents start after the simulator.
  run_for(1.0, false);
  EXPECT_EQ(drives.drive(0).state(), protocol::DriveState::kDisabled);
  EXPECT_EQ(last_status.state, protocol::DriveState::kDisabled);
  const Eigen::Vector3d start_W = sim.T_W_base(0).translation();
  const Eigen::Vector3d other_start_W = sim.T_W_base(1).translation();
  const Eigen::Isometry3d odo_start = sim.odometry_T_Ai_base(0);
  integrate = true;
  run_for(3.0, true);
  EXPECT_EQ(drives.drive(0).state(), protocol::DriveState::kRunning);
  EXPECT_EQ(last_status.state, protocol::DriveState::kRunning);
  EXPECT_NEAR(odometry_frames, 150, 1);  // 50 Hz
  EXPECT_GE(status_frames, 30);
  const double moved = (sim.T_W_base(0).translation() - start_W).norm();
  EXPECT_GT(moved, 0.9) << "0.5 m/s for 3 s, after the 1.5 m/s^2 ramp";
  EXPECT_LT((sim.T_W_base(1).translation() - other_start_W).norm(), 0.02) << "robot 2 was not commanded";
  // The agent's integration of the wheel odometry is the simulator's (drifting) odometry.
  const Eigen::Isometry3d odo_end = sim.odometry_T_Ai_base(0);
  const double yaw0 = std::atan2(odo_start.linear()(1, 0), odo_start.linear()(0, 0));
  const Eigen::Vector3d d = odo_end.translation() - odo_start.translation();
  Eigen::Isometry3d odo = Eigen::Isometry3d::Identity();  // the motion since integration began, planar
  odo.translation() << std::cos(yaw0) * d.x() + std::sin(yaw0) * d.y(), -std::sin(yaw0) * d.x() + std::cos(yaw0) * d.y(), 0;
  odo.linear() = Eigen::AngleAxisd(std::atan2(odo_end.linear()(1, 0), odo_end.linear()(0, 0)) - yaw0,
                                   Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Pose2f p = integrator.planar();
  EXPECT_NEAR(p.x, odo.translation().x(), 0.02);
  EXPECT_NEAR(p.y, odo.translation().y(), 0.02);
  EXPECT_NEAR(p.yaw, std::atan2(odo.linear()(1, 0), odo.linear()(0, 0)), 0.01);
  EXPECT_GT(lidar.chunks[0], 350);  // one slice per step at the default 10 Hz / 1 degree
  EXPECT_GT(lidar.points, 10000u);

  // The agent goes quiet: the drive times out and the vehicle comes to rest.
  run_for(1.5, false);
  EXPECT_EQ(drives.drive(0).state(), protocol::DriveState::kCommandTimeout);
  EXPECT_EQ(last_status.state, protocol::DriveState::kCommandTimeout);
  const Eigen::Vector3d rest = sim.T_W_base(0).translation();
  run_for(0.5, false);
  EXPECT_LT((sim.T_W_base(0).translation() - rest).norm(), 0.01);
  EXPECT_EQ(drives.drive(0).counters().timeouts, 1u);
}

}  // namespace
}  // namespace muitare::sim::hil
