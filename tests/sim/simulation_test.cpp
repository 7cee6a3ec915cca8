// Whole-simulation behaviour: lidar chunks and timing, ranges within noise, explored volume, metrics,
// determinism (hash of scans and metrics over two runs).
#include "sim/drivers/test_drivers.hpp"
#include "sim/metrics/explored_volume.hpp"
#include "sim/simulation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace muitare::sim {
namespace {

struct Hasher {
  uint64_t h = 1469598103934665603ULL;
  void add(const void* p, size_t n) {
    const auto* b = static_cast<const uint8_t*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ULL;
  }
  template <typename T>
  void add(const T& v) { add(&v, sizeof v); }
};

uint64_t run_hash(ScenarioConfig cfg, int steps) {
  Simulation sim(cfg);
  std::vector<WanderDriver> drivers;
  for (int i = 0; i < cfg.robots; ++i) drivers.emplace_back(100 + i);
  std::vector<std::vector<LidarPoint>> scan(cfg.robots);
  Hasher h;
  for (int k = 0; k < steps; ++k) {
    for (int i = 0; i < cfg.robots; ++i) {
      std::vector<LidarPoint> full;
      for (const auto& c : sim.take_lidar(i)) {
        for (const auto& p : c.points) {
          h.add(p.x); h.add(p.y); h.add(p.z); h.add(p.ring); h.add(p.azimuth_cdeg);
        }
        h.add(c.T_Ai_base);
        h.add(c.stamp_us);
        scan[i].insert(scan[i].end(), c.points.begin(), c.points.end());
        if (c.ends_scan) full.swap(scan[i]), scan[i].clear();
      }
      const VelocityCommand cmd = drivers[i].update(full, cfg.physics_dt_s);
      sim.set_velocity_command(i, cmd.forward_mps, cmd.yaw_rate_rps);
    }
    sim.step();
  }
  for (int i = 0; i < cfg.robots; ++i) {
    const RobotMetrics m = sim.robot_metrics(i);
    h.add(m.distance_m); h.add(m.collisions); h.add(m.stuck_time_s);
    const Eigen::Matrix4d T = sim.T_W_base(i).matrix();
    h.add(T.data(), sizeof(double) * 16);
  }
  h.add(sim.explored().explored_voxels());
  return h.h;
}

TEST(Simulation, DeterministicScansAndMetrics) {
  ScenarioConfig cfg;
  cfg.world = "rooms";
  cfg.robots = 3;
  cfg.seed = 17;
  const uint64_t a = run_hash(cfg, 300), b = run_hash(cfg, 300);
  EXPECT_EQ(a, b);
  cfg.parallel_lidar = false;  // the two-lane split never changes a result
  EXPECT_EQ(run_hash(cfg, 300), a);
  cfg.seed = 18;
  EXPECT_NE(run_hash(cfg, 300), a);
}

TEST(Simulation, LidarChunksFollowTheSweep) {
  ScenarioConfig cfg;
  cfg.world = "loop";
  cfg.robots = 1;
  cfg.lidar.range_noise_stddev_m = 0;
  Simulation sim(cfg);
  uint32_t scans = 0;
  for (int k = 0; k < 25; ++k) {
    sim.step();
    const auto chunks = sim.take_lidar(0);
    ASSERT_EQ(chunks.size(), 1u);
    const LidarChunk& c = chunks[0];
    EXPECT_EQ(c.stamp_us, sim.sim_time_us());
    EXPECT_EQ(c.end_column - c.first_column, 36);
    EXPECT_EQ(c.scan_index, static_cast<uint32_t>(k / 10));
    EXPECT_EQ(c.ends_scan, k % 10 == 9);
    scans += c.ends_scan;
    for (const auto& p : c.points) {
      EXPECT_GE(p.azimuth_cdeg, c.first_column * 100);
      EXPECT_LT(p.azimuth_cdeg, c.end_column * 100);
      EXPECT_LT(p.ring, 16);
    }
  }
  EXPECT_EQ(scans, 2u);
  EXPECT_TRUE(sim.take_lidar(0).empty());  // taken
  // Other timing: a 5 ms step at 20 Hz sweeps 36 columns; at 7 Hz, steps hold 25 or 26 columns and some
  // steps cross a revolution boundary, giving two chunks.
  cfg.lidar.rotation_hz = 7;
  Simulation sim7(cfg);
  int total = 0, ends = 0;
  for (int k = 0; k < 143; ++k) {
    sim7.step();
    for (const auto& c : sim7.take_lidar(0)) {
      total += c.end_column - c.first_column;
      ends += c.ends_scan;
    }
  }
  EXPECT_EQ(total, static_cast<int>(std::floor(1.43 * 7 * 360 + 1e-9)));
  EXPECT_EQ(ends, 10);
}

TEST(Simulation, FloorRangesWithinNoise) {
  ScenarioConfig cfg;
  cfg.world = "rooms";
  cfg.robots = 1;
  cfg.lidar.range_noise_stddev_m = 0.02;
  cfg.explicit_starts = {{5, 5, 0, 0.3}};
  Simulation sim(cfg);
  for (int k = 0; k < 100; ++k) sim.step();  // settle
  sim.take_lidar(0);
  for (int k = 0; k < 10; ++k) sim.step();
  const Eigen::Isometry3d T_W_sensor = sim.T_W_base(0) * sim.T_base_sensor_iso();
  int n = 0;
  double sum = 0, sum2 = 0;
  for (const auto& c : sim.take_lidar(0))
    for (const auto& p : c.points) {
      if (p.ring > 3) continue;  // rings at -15..-9 degrees: they hit the floor within 4.6 m (rooms are 10 m)
      const double el = (-15.0 + 2.0 * p.ring) * M_PI / 180.0, az = p.azimuth_cdeg * M_PI / 18000.0;
      const Eigen::Vector3d d_W =
          T_W_sensor.linear() * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const double r = std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
      const double expected = -T_W_sensor.translation().z() / d_W.z();  // the floor plane z = 0
      if (std::abs(r - expected) > 0.1) continue;  // 5 sigma: a crate or wall in the way
      const double e = r - expected;
      ++n;
      sum += e;
      sum2 += e * e;
    }
  ASSERT_GT(n, 1000);
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.01);
  EXPECT_NEAR(sd, 0.02, 0.004);
}

TEST(Simulation, RobotsSeeEachOther) {
  ScenarioConfig cfg;
  cfg.world = "rooms";
  cfg.robots = 2;
  cfg.lidar.range_noise_stddev_m = 0;
  cfg.explicit_starts = {{3, 5, 0, 0}, {7, 5, 0, 0}};  // robot 1 is 4 m ahead of robot 0
  Simulation sim(cfg);
  for (int k = 0; k < 10; ++k) sim.step();
  double best = 1e9;
  for (const auto& c : sim.take_lidar(0))
    for (const auto& p : c.points)
      if (p.azimuth_cdeg == 0 && p.ring == 4) best = p.x;  // -7 degrees: meets the chassis 0.28 m above ground
  EXPECT_NEAR(best, 4.0 - 0.45, 0.05);  // the other chassis' rear face
}

TEST(Simulation, ExploredVolumeMonotoneAndBounded) {
  ScenarioConfig cfg;
  cfg.world = "rooms";
  cfg.robots = 2;
  Simulation sim(cfg);
  sim.set_velocity_command(0, 1.0, 0.3);
  sim.set_velocity_command(1, 1.0, -0.3);
  double prev = 0;
  for (int k = 0; k < 300; ++k) {
    sim.step();
    EXPECT_GE(sim.explored_volume_m3(), prev);
    prev = sim.explored_volume_m3();
  }
  EXPECT_GT(prev, 100.0);
  const ExploredVolume& ev = sim.explored();
  EXPECT_LE(ev.explored_explorable_voxels(), ev.explorable_voxels());
  // The reference: 6 rooms of about 10 x 10 x 2.5 m, minus walls and crates.
  EXPECT_GT(sim.explorable_volume_m3(), 1200.0);
  EXPECT_LT(sim.explorable_volume_m3(), 30 * 20 * 4.0);  // 3 m above ground, in whole 1 m voxels
}

TEST(Simulation, GroundTruthFrames) {
  ScenarioConfig cfg;
  cfg.world = "loop";
  cfg.robots = 2;
  cfg.odometry.translation_stddev_per_sqrt_m = 0;
  cfg.odometry.yaw_stddev_deg_per_sqrt_m = 0;
  Simulation sim(cfg);
  sim.set_velocity_command(0, 1.0, 0.2);
  for (int k = 0; k < 200; ++k) sim.step();
  // Without drift, odometry is the true pose relative to the start frame.
  const Eigen::Isometry3d T_A_base = sim.T_W_Ai(0).inverse() * sim.T_W_base(0);
  EXPECT_TRUE(T_A_base.isApprox(sim.odometry_T_Ai_base(0), 1e-6));
  EXPECT_TRUE((sim.T_Ai_Aj(0, 1) * sim.T_Ai_Aj(1, 0)).isApprox(Eigen::Isometry3d::Identity(), 1e-9));
  EXPECT_NEAR(sim.robot_metrics(0).distance_m, 2.0 - 0.5 * 1.5 * (1 / 1.5) * (1 / 1.5) + 0.0, 0.4);
  EXPECT_GT(sim.trajectory(0).size(), 15u);
  const Pose3f p = sim.odometry(0);
  EXPECT_NEAR(p.t.x, T_A_base.translation().x(), 1e-4);
}

}  // namespace
}  // namespace muitare::sim
