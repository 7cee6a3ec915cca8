#include "sim/simulation.hpp"

#include <gtest/gtest.h>

namespace muitare::sim {
TEST(SimulationSmoke, RoomsDriveAndScan) {
  ScenarioConfig cfg;
  cfg.world = "rooms";
  cfg.robots = 2;
  Simulation sim(cfg);
  for (int i = 0; i < 2; ++i) sim.set_velocity_command(i, 1.0, 0.2);
  size_t points = 0;
  int scans = 0;
  for (int k = 0; k < 200; ++k) {
    sim.step();
    for (auto& c : sim.take_lidar(0)) {
      points += c.points.size();
      scans += c.ends_scan;
    }
  }
  EXPECT_EQ(scans, 20);
  EXPECT_GT(points, 20u * 3000u);
  EXPECT_GT(sim.robot_metrics(0).distance_m, 1.0);
  EXPECT_GT(sim.explored_volume_m3(), 100.0);
  EXPECT_GT(sim.explorable_volume_m3(), 500.0);
}
}  // namespace muitare::sim
