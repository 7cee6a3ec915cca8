// Vehicles: climb every garage ramp to every floor, never pass through walls at 3 m/s, respect the
// acceleration limit, stay upright.
#include "sim/drivers/test_drivers.hpp"
#include "sim/simulation.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace muitare::sim {
namespace {

ScenarioConfig light(const std::string& world) {
  ScenarioConfig cfg;
  cfg.world = world;
  cfg.robots = 1;
  cfg.lidar.horizontal_resolution_deg = 20;  // the lidar is not under test here: keep it cheap
  cfg.lidar.channels = 2;
  cfg.lidar.min_elevation_deg = -10;
  cfg.lidar.max_elevation_deg = 10;
  return cfg;
}

double yaw_of(const Eigen::Isometry3d& T) { return std::atan2(T.linear()(1, 0), T.linear()(0, 0)); }

TEST(Vehicle, ClimbsEveryGarageRampAndReachesEveryFloor) {
  ScenarioConfig cfg = light("garage");
  cfg.size_scale = 0.5;
  // Learn the ramps of this garage.
  std::vector<Ramp> ramps;
  {
    ScenarioConfig probe = cfg;
    Simulation s(probe);
    ramps = s.world().ramps;
    ASSERT_EQ(ramps.size(), 4u);
  }
  for (const Ramp& ramp : ramps) {
    const Eigen::Vector3d dir = (ramp.top - ramp.bottom).normalized();
    const Eigen::Vector3d start = ramp.bottom - dir * 3.0;
    cfg.explicit_starts = {{start.x(), start.y(), ramp.bottom.z(), std::atan2(dir.y(), dir.x())}};
    Simulation sim(cfg);
    const Eigen::Vector3d beyond = ramp.top + Eigen::Vector3d(dir.x(), dir.y(), 0).normalized() * 3.0;
    WaypointDriver driver({ramp.bottom.head<2>(), ramp.top.head<2>(), beyond.head<2>()}, 2.0, 0.8);
    double min_up = 1.0;
    for (int k = 0; k < 3000 && !driver.done(); ++k) {
      const Eigen::Isometry3d T = sim.T_W_base(0);
      const VelocityCommand c = driver.update(T.translation().head<2>(), yaw_of(T));
      sim.set_velocity_command(0, c.forward_mps, c.yaw_rate_rps);
      sim.step();
      min_up = std::min(min_up, sim.T_W_base(0).linear()(2, 2));
    }
    EXPECT_TRUE(driver.done()) << "ramp " << ramp.from_floor << " -> " << ramp.to_floor << " stuck at "
                               << sim.T_W_base(0).translation().transpose();
    const double z = sim.T_W_base(0).translation().z();
    const double expected = sim.world().floor_levels[ramp.to_floor] + sim.T_W_base(0).translation().z() * 0 + 0.28;
    EXPECT_NEAR(z, expected, 0.15) << "ramp " << ramp.from_floor << " -> " << ramp.to_floor;
    EXPECT_GT(min_up, std::cos(20.0 * M_PI / 180.0)) << "tilted more than the ramp";
  }
}

TEST(Vehicle, NoTunnellingThroughWallsAtTopSpeed) {
  for (double yaw : {-M_PI / 2, M_PI, -M_PI / 2 + 0.3}) {
    ScenarioConfig cfg = light("rooms");
    cfg.explicit_starts = {{5, 4, 0, yaw}};  // outer walls at y = 0 and x = 0 (0.2 m thick, outside)
    cfg.vehicle.max_accel_mps2 = 5.0;
    Simulation sim(cfg);
    sim.set_velocity_command(0, 3.0, 0.0);
    double max_speed = 0;
    for (int k = 0; k < 500; ++k) {
      sim.step();
      const Eigen::Vector3d p = sim.T_W_base(0).translation();
      max_speed = std::max(max_speed, (sim.T_W_base(0).translation() - p).norm());
      ASSERT_GT(p.y(), 0.25) << "passed the wall at step " << k;
      ASSERT_GT(p.x(), 0.25) << "passed the wall at step " << k;
    }
    const RobotMetrics m = sim.robot_metrics(0);
    EXPECT_GE(m.collisions, 1);
    EXPECT_GT(m.stuck_time_s, 1.0);
  }
}

TEST(Vehicle, AccelerationAndSpeedLimits) {
  ScenarioConfig cfg = light("loop");
  cfg.explicit_starts = {{6, 2, 0, 0}};  // south corridor, facing +x
  Simulation sim(cfg);
  sim.set_velocity_command(0, 10.0, 0.0);  // clamped to 3 m/s
  Eigen::Vector3d prev = sim.T_W_base(0).translation();
  double max_v = 0;
  std::vector<double> v;
  for (int k = 0; k < 150; ++k) {
    sim.step();
    const Eigen::Vector3d p = sim.T_W_base(0).translation();
    v.push_back((p - prev).head<2>().norm() / cfg.physics_dt_s);
    max_v = std::max(max_v, v.back());
    prev = p;
  }
  EXPECT_LT(max_v, 3.05);
  EXPECT_NEAR(v[99], 1.5, 0.1);  // 1.5 m/s^2 for 1 s
  EXPECT_GT(sim.T_W_base(0).linear()(2, 2), 0.99);
}

TEST(Vehicle, ParkedRobotDoesNotCreepOnASlope) {
  ScenarioConfig cfg = light("garage");
  cfg.size_scale = 0.5;
  Simulation probe(cfg);
  const Ramp ramp = probe.world().ramps[0];
  const Eigen::Vector3d mid = (ramp.bottom + ramp.top) / 2;
  const Eigen::Vector3d dir = (ramp.top - ramp.bottom).normalized();
  cfg.explicit_starts = {{mid.x(), mid.y(), mid.z(), std::atan2(dir.y(), dir.x()) + 0.4}};
  Simulation sim(cfg);
  for (int k = 0; k < 50; ++k) sim.step();  // settle
  const Eigen::Vector3d p0 = sim.T_W_base(0).translation();
  for (int k = 0; k < 500; ++k) sim.step();
  EXPECT_LT((sim.T_W_base(0).translation() - p0).norm(), 0.05);
}

}  // namespace
}  // namespace muitare::sim
