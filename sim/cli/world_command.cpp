// muitare-sim world NAME: builds the world, writes its top view (with free space) and its statistics.
#include "sim/cli/commands.hpp"
#include "sim/cli/flags.hpp"
#include "sim/lidar/ray_caster.hpp"
#include "sim/picture/top_view.hpp"
#include "sim/scenario_config.hpp"
#include "sim/world/free_space.hpp"
#include "sim/world/world_factory.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace muitare::sim::cli {

int world_command(int argc, char** argv) {
  const Flags flags(argc, argv, {"seed", "scale", "out", "mpp"});
  if (flags.positionals().size() != 1) throw UsageError("expects exactly one world NAME");
  ScenarioConfig cfg;
  cfg.world = flags.positionals()[0];
  cfg.seed = flags.seed("seed", 1);
  cfg.size_scale = flags.number("scale", 1.0, 0.05, 4.0);
  cfg.robots = 1;
  validate(cfg);
  const std::string out = flags.text("out", ".");
  std::filesystem::create_directories(out);

  const auto t0 = std::chrono::steady_clock::now();
  const World world = make_world(cfg.world, cfg.seed, cfg.size_scale);
  const RayCaster caster(world.mesh);
  const FreeSpaceGraph fs(world, caster);
  const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  TopViewImage image(world, caster, flags.number("mpp", 0.0, 0.0, 10.0));
  image.draw_free_space(fs);
  for (const auto& r : world.ramps) {
    image.draw_marker(r.bottom.head<2>(), {255, 220, 0}, MarkerShape::kCircle, 5);
    image.draw_marker(r.top.head<2>(), {255, 120, 0}, MarkerShape::kSquare, 5);
  }
  image.write_png(out + "/world.png");

  const int comp = fs.main_component();
  int drivable = 0;
  for (const auto& c : fs.cells()) drivable += c.drivable;
  std::ofstream stats(out + "/world.txt");
  const auto& b = world.bounds;
  char line[512];
  std::snprintf(line, sizeof line,
                "world %s\nseed %llu\nscale %g\nbounds_min %.2f %.2f %.2f\nbounds_max %.2f %.2f %.2f\ntriangles %zu\n"
                "floors %zu\nramps %zu\ndrivable_cells %d\nlargest_component_cells %d\nfloors_in_largest_component %zu\n"
                "cell_m %.2f\nbuild_seconds %.3f\n",
                world.name.c_str(), static_cast<unsigned long long>(cfg.seed), cfg.size_scale, b.min.x(), b.min.y(),
                b.min.z(), b.max.x(), b.max.y(), b.max.z(), world.mesh.triangles.size(), world.floor_levels.size(),
                world.ramps.size(), drivable, fs.component_size(comp), fs.floors_of_component(comp).size(),
                fs.config().cell_m, build_s);
  stats << line;
  std::fputs(line, stdout);
  std::printf("wrote %s/world.png (%dx%d) and %s/world.txt\n", out.c_str(), image.width(), image.height(), out.c_str());
  return 0;
}

}  // namespace muitare::sim::cli
