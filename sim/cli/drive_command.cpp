// muitare-sim drive NAME: drives robots with a test driver (wander or circle) for a while, prints the
// metrics and writes their true paths over the world's top view (DIR/paths.png).
#include "sim/cli/commands.hpp"
#include "sim/cli/flags.hpp"
#include "sim/drivers/test_drivers.hpp"
#include "sim/picture/top_view.hpp"
#include "sim/simulation.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

namespace muitare::sim::cli {

int drive_command(int argc, char** argv) {
  const Flags flags(argc, argv, {"robots", "seed", "scale", "seconds", "driver", "placement", "out", "columns"});
  if (flags.positionals().size() != 1) throw UsageError("expects exactly one world NAME");
  ScenarioConfig cfg;
  cfg.world = flags.positionals()[0];
  cfg.robots = static_cast<int>(flags.integer("robots", 3, 1, 64));
  cfg.seed = flags.seed("seed", 1);
  cfg.size_scale = flags.number("scale", 1.0, 0.05, 4.0);
  cfg.start_placement = parse_start_placement(flags.text("placement", "random"), "--placement");
  if (flags.has("columns")) cfg.lidar.horizontal_resolution_deg = 360.0 / static_cast<double>(flags.integer("columns", 360, 8, 7200));
  const double seconds = flags.number("seconds", 60.0, 0.0, 36000.0);
  const std::string driver = flags.text("driver", "wander");
  if (driver != "wander" && driver != "circle") throw UsageError("flag --driver: '" + driver + "' (wander, circle)");
  const std::string out = flags.text("out", ".");
  std::filesystem::create_directories(out);

  Simulation sim(cfg);
  std::vector<WanderDriver> wander;
  std::vector<std::vector<LidarPoint>> scan(cfg.robots);
  for (int i = 0; i < cfg.robots; ++i) wander.emplace_back(cfg.seed * 131 + i);
  const auto t0 = std::chrono::steady_clock::now();
  const long steps = std::lround(seconds / cfg.physics_dt_s);
  for (long k = 0; k < steps; ++k) {
    for (int i = 0; i < cfg.robots; ++i) {
      std::vector<LidarPoint> full;
      for (auto& c : sim.take_lidar(i)) {
        scan[i].insert(scan[i].end(), c.points.begin(), c.points.end());
        if (c.ends_scan) full.swap(scan[i]), scan[i].clear();
      }
      VelocityCommand cmd = driver == "circle" ? VelocityCommand{1.0, 0.3} : wander[i].update(full, cfg.physics_dt_s);
      sim.set_velocity_command(i, cmd.forward_mps, cmd.yaw_rate_rps);
    }
    sim.step();
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  TopViewImage image(sim.world(), sim.ray_caster());
  for (int i = 0; i < cfg.robots; ++i) {
    std::vector<Eigen::Vector2d> xy;
    for (const auto& p : sim.trajectory(i)) xy.push_back(p.head<2>());
    image.draw_path(xy, robot_colour(i), 2);
    if (!xy.empty()) {
      image.draw_marker(xy.front(), robot_colour(i), MarkerShape::kSquare, 7);
      image.draw_marker(xy.back(), robot_colour(i), MarkerShape::kCircle, 7);
    }
  }
  image.write_png(out + "/paths.png");
  std::printf("world %s seed %llu robots %d sim_seconds %.1f wall_seconds %.2f x_realtime %.1f\n", sim.world().name.c_str(),
              static_cast<unsigned long long>(cfg.seed), cfg.robots, sim.sim_time(), wall, sim.sim_time() / std::max(wall, 1e-9));
  std::printf("explored_m3 %.1f explorable_m3 %.1f explored_of_explorable_m3 %.1f\n", sim.explored_volume_m3(),
              sim.explorable_volume_m3(), sim.explored_explorable_volume_m3());
  for (int i = 0; i < cfg.robots; ++i) {
    const RobotMetrics m = sim.robot_metrics(i);
    const Eigen::Isometry3d err = sim.T_W_Ai(i).inverse() * sim.T_W_base(i);
    const Eigen::Vector3d drift = err.translation() - sim.odometry_T_Ai_base(i).translation();
    std::printf("robot %d distance_m %.1f collisions %d stuck_s %.1f odometry_error_m %.2f z %.2f\n", i, m.distance_m,
                m.collisions, m.stuck_time_s, drift.norm(), sim.T_W_base(i).translation().z());
  }
  std::printf("wrote %s/paths.png\n", out.c_str());
  return 0;
}

}  // namespace muitare::sim::cli
