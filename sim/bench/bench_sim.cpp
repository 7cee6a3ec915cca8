// bench-sim: ray casting, scan cost, physics step cost and x-real-time of the simulator on the
// full-size garage and campus. Prints "BENCH sim.<name> <value> <unit>"; MUITARE_BENCH_ONLY filters.
#include "sim/lidar/ray_caster.hpp"
#include "sim/lidar/spinning_lidar.hpp"
#include "sim/physics/physics_world.hpp"
#include "sim/simulation.hpp"
#include "sim/world/free_space.hpp"
#include "sim/world/world_factory.hpp"

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
// Process CPU time: on a machine shared with other jobs, wall time also counts their load.
double cpu_seconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

std::string g_only;
bool wanted(const std::string& name) { return name.rfind(g_only, 0) == 0 || g_only.rfind(name, 0) == 0; }
void report(const std::string& name, double value, const char* unit) {
  if (name.rfind(g_only, 0) == 0) std::printf("BENCH %s %.4g %s\n", name.c_str(), value, unit);
  std::fflush(stdout);
}

}  // namespace

int main() {
  using namespace muitare::sim;
  if (const char* only = std::getenv("MUITARE_BENCH_ONLY")) g_only = only;
  for (const std::string world_name : {"garage", "campus"}) {
    const std::string w = "sim." ;
    const bool any = wanted(w + "rays_per_s." + world_name) || wanted(w + "scan_ms." + world_name) ||
                     wanted(w + "physics_step_us." + world_name) || wanted(w + "world_build_s." + world_name);
    if (any) {
      const auto t0 = Clock::now();
      const World world = make_world(world_name, 1, 1.0);
      const RayCaster caster(world.mesh);
      const FreeSpaceGraph fs(world, caster);
      report(w + "world_build_s." + world_name, seconds_since(t0), "s");
      // Scans from drivable cells spread over the world.
      const SpinningLidar lidar(LidarConfig{});
      std::vector<Eigen::Vector3f> origins;
      for (size_t i = 0; i < fs.cells().size() && origins.size() < 50; i += fs.cells().size() / 50 + 1)
        if (fs.cells()[i].drivable) origins.push_back((fs.cell_centre(fs.cells()[i]) + Eigen::Vector3d(0, 0, 0.72)).cast<float>());
      std::vector<float> dist(lidar.channels());
      const auto t1 = Clock::now();
      long rays = 0;
      for (int rep = 0; rep < 4; ++rep)
        for (const auto& o : origins)
          for (int c = 0; c < lidar.columns(); ++c) {
            caster.cast_distances(o, lidar.column_directions(c), lidar.channels(), 0.0f, 100.0f, dist.data());
            rays += lidar.channels();
          }
      const double dt = seconds_since(t1);
      report(w + "rays_per_s." + world_name, rays / dt, "rays/s");
      report(w + "scan_ms." + world_name, dt / (4.0 * origins.size()) * 1e3, "ms");
      // Physics alone: 3 robots driving in circles.
      PhysicsWorld physics(world.mesh, VehicleConfig{}, 0.01);
      for (int i = 0; i < 3; ++i) {
        physics.add_robot(fs.cell_centre(fs.cells()[fs.cells().size() / 4 * (i + 1)]), 0.0);
        physics.set_command(i, 1.5, 0.3);
      }
      const auto t2 = Clock::now();
      const int steps = 2000;
      for (int k = 0; k < steps; ++k) physics.step();
      report(w + "physics_step_us." + world_name + ".3", seconds_since(t2) / steps * 1e6, "us");
    }
    for (int robots = 1; robots <= 3; ++robots) {
      const std::string name = w + "x_realtime." + world_name + "." + std::to_string(robots);
      if (!wanted(name)) continue;
      ScenarioConfig cfg;
      cfg.world = world_name;
      cfg.robots = robots;
      cfg.seed = 1;
      Simulation sim(cfg);
      for (int i = 0; i < robots; ++i) sim.set_velocity_command(i, 1.5, 0.2);
      const auto t0 = Clock::now();
      const double c0 = cpu_seconds();
      const int steps = 1000;  // 10 s simulated
      size_t points = 0;
      for (int k = 0; k < steps; ++k) {
        sim.step();
        for (int i = 0; i < robots; ++i)
          for (const auto& c : sim.take_lidar(i)) points += c.points.size();
      }
      const double wall = seconds_since(t0), cpu = cpu_seconds() - c0;
      report(name, sim.sim_time() / wall, "x");
      report(w + "x_realtime_per_cpu." + world_name + "." + std::to_string(robots), sim.sim_time() / cpu, "x");
      if (robots == 3) report(w + "points_per_scan." + world_name, points / (sim.sim_time() * 10.0 * robots), "points");
    }
  }
  return 0;
}
