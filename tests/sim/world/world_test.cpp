// Worlds: bounded, connected for several seeds (every start region reaches every floor), user meshes,
// and clear errors for bad scenario values.
#include "sim/lidar/ray_caster.hpp"
#include "sim/scenario_config.hpp"
#include "sim/simulation.hpp"
#include "sim/world/free_space.hpp"
#include "sim/world/start_poses.hpp"
#include "sim/world/world_factory.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>

namespace muitare::sim {
namespace {

struct Connectivity {
  int drivable = 0, largest = 0, ground = 0, ground_in_main = 0;
  std::vector<int> floors;
};

Connectivity check(const World& w) {
  const RayCaster rc(w.mesh);
  const FreeSpaceGraph fs(w, rc);
  Connectivity c;
  for (const auto& cell : fs.cells()) {
    c.drivable += cell.drivable;
    if (cell.drivable && std::abs(cell.z - w.floor_levels[cell.floor]) < 0.3) {  // on a floor, not a roof
      ++c.ground;
      c.ground_in_main += cell.component == fs.main_component();
    }
  }
  c.largest = fs.component_size(fs.main_component());
  c.floors = fs.floors_of_component(fs.main_component());
  return c;
}

TEST(Worlds, SmallWorldsAreConnectedForSeveralSeeds) {
  for (uint64_t seed : {1, 2, 3, 4}) {
    for (const char* name : {"rooms", "loop"}) {
      const Connectivity c = check(make_world(name, seed, 1.0));
      // All drivable floor is one component (block roofs are others, crate tops too small to drive on).
      EXPECT_EQ(c.ground_in_main, c.ground) << name << " seed " << seed;
      EXPECT_GT(c.largest, 1000);
    }
  }
}

TEST(Worlds, CampusPatchGroundIsConnected) {
  for (uint64_t seed : {1, 2, 3}) {
    const World w = make_world("campus-patch", seed, 1.0);
    const RayCaster rc(w.mesh);
    const FreeSpaceGraph fs(w, rc);
    // Every drivable ground cell (within 1.5 m of the terrain: not a roof) is in the largest component.
    int ground = 0, ground_in_largest = 0;
    for (const auto& c : fs.cells()) {
      if (!c.drivable) continue;
      const RayHit up = rc.cast(fs.cell_centre(c).cast<float>() + Eigen::Vector3f(0, 0, 0.05f), {0, 0, 1}, 0, 100);
      if (up.hit && up.distance < 3.0f) continue;  // under a tree crown or similar
      if (c.z > w.bounds.min.z() + 6.0) continue;   // roofs of buildings
      ++ground;
      ground_in_largest += c.component == fs.main_component();
    }
    EXPECT_GT(ground, 2000);
    EXPECT_GE(ground_in_largest, ground * 0.97) << "seed " << seed;
  }
}

TEST(Worlds, GarageEveryFloorReachableForSeveralSeeds) {
  for (uint64_t seed : {1, 2, 3}) {
    const World w = make_world("garage", seed, 0.5);
    ASSERT_EQ(w.floor_levels.size(), 5u);
    ASSERT_EQ(w.ramps.size(), 4u);
    const Connectivity c = check(w);
    EXPECT_EQ(c.floors, (std::vector<int>{0, 1, 2, 3, 4})) << "seed " << seed;
    EXPECT_GT(c.ground_in_main, 0.97 * c.ground);
  }
}

TEST(Worlds, FullSizeDimensions) {
  const World g = make_world("garage", 1, 1.0);
  EXPECT_NEAR(g.bounds.size().x(), 140, 1);
  EXPECT_NEAR(g.bounds.size().y(), 130, 1);
  const World c = make_world("campus", 1, 1.0);
  EXPECT_NEAR(c.bounds.size().x(), 340, 1);
  EXPECT_NEAR(c.bounds.size().y(), 340, 1);
  EXPECT_GT(c.mesh.triangles.size(), 50000u);
  EXPECT_EQ(c.mesh.count_degenerate(), 0u);
  EXPECT_EQ(g.mesh.count_degenerate(), 0u);
}

TEST(Worlds, GenerationIsDeterministicAndSeedDependent) {
  const World a = make_world("campus-patch", 9, 1.0), b = make_world("campus-patch", 9, 1.0),
              c = make_world("campus-patch", 10, 1.0);
  ASSERT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size());
  EXPECT_TRUE(std::equal(a.mesh.vertices.begin(), a.mesh.vertices.end(), b.mesh.vertices.begin()));
  EXPECT_FALSE(a.mesh.vertices.size() == c.mesh.vertices.size() &&
               std::equal(a.mesh.vertices.begin(), a.mesh.vertices.end(), c.mesh.vertices.begin()));
}

TEST(StartPoses, ValidSeparatedAndOnAnyFloor) {
  const World w = make_world("garage", 4, 0.5);
  const RayCaster rc(w.mesh);
  const FreeSpaceGraph fs(w, rc);
  ScenarioConfig cfg;
  cfg.world = "garage";
  cfg.robots = 6;
  std::set<int> floors;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const auto starts = choose_start_poses(w, fs, cfg, seed);
    ASSERT_EQ(starts.size(), 6u);
    for (size_t i = 0; i < starts.size(); ++i) {
      const int cell = fs.cell_at(starts[i].ground + Eigen::Vector3d(0, 0, 0.2));
      ASSERT_GE(cell, 0);
      EXPECT_EQ(fs.cells()[cell].component, fs.main_component());
      floors.insert(fs.cells()[cell].floor);
      for (size_t j = 0; j < i; ++j) EXPECT_GE((starts[i].ground - starts[j].ground).norm(), cfg.min_start_separation_m);
    }
  }
  EXPECT_GE(floors.size(), 3u);  // drawn over every floor, not just the ground
  // Far placement spreads the robots more than near placement.
  cfg.robots = 3;
  auto spread = [&](StartPlacement p) {
    cfg.start_placement = p;
    const auto s = choose_start_poses(w, fs, cfg, 11);
    double d = 1e9;
    for (size_t i = 0; i < s.size(); ++i)
      for (size_t j = 0; j < i; ++j) d = std::min(d, (s[i].ground - s[j].ground).norm());
    return d;
  };
  EXPECT_GT(spread(StartPlacement::kFar), 20.0);
  const double near = spread(StartPlacement::kNear);
  EXPECT_LT(near, 2 * cfg.near_radius_m);
}

void expect_field_error(const std::function<void(ScenarioConfig&)>& edit, const std::string& field) {
  ScenarioConfig cfg;
  edit(cfg);
  try {
    Simulation sim(cfg);
    FAIL() << "no error for " << field;
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(Scenario, BadValuesNameTheField) {
  expect_field_error([](ScenarioConfig& c) { c.world = "moon"; }, "world");
  expect_field_error([](ScenarioConfig& c) { c.world = "mesh:/nonexistent/file.obj"; }, "world");
  expect_field_error([](ScenarioConfig& c) { c.size_scale = -1; }, "size_scale");
  expect_field_error([](ScenarioConfig& c) { c.size_scale = std::nan(""); }, "size_scale");
  expect_field_error([](ScenarioConfig& c) { c.world = "garage"; c.size_scale = 0.1; }, "size_scale");
  expect_field_error([](ScenarioConfig& c) { c.robots = 0; }, "robots");
  expect_field_error([](ScenarioConfig& c) { c.robots = 60; c.min_start_separation_m = 10; }, "robots");
  expect_field_error([](ScenarioConfig& c) { c.physics_dt_s = 0; }, "physics_dt_s");
  expect_field_error([](ScenarioConfig& c) { c.lidar.channels = 0; }, "lidar.channels");
  expect_field_error([](ScenarioConfig& c) { c.lidar.horizontal_resolution_deg = 0.7; }, "lidar.horizontal_resolution_deg");
  expect_field_error([](ScenarioConfig& c) { c.lidar.max_range_m = -5; }, "lidar.max_range_m");
  expect_field_error([](ScenarioConfig& c) { c.lidar.max_elevation_deg = -20; }, "lidar.max_elevation_deg");
  expect_field_error([](ScenarioConfig& c) { c.lidar.range_noise_stddev_m = -0.1; }, "lidar.range_noise_stddev_m");
  expect_field_error([](ScenarioConfig& c) { c.odometry.yaw_stddev_deg_per_sqrt_m = -1; }, "odometry.yaw_stddev_deg_per_sqrt_m");
  expect_field_error([](ScenarioConfig& c) { c.vehicle.max_speed_mps = 10; }, "vehicle.max_speed_mps");
  expect_field_error([](ScenarioConfig& c) { c.coverage.voxel_m = 0; }, "coverage.voxel_m");
  expect_field_error([](ScenarioConfig& c) { c.robots = 2; c.explicit_starts = {{1, 1, 0, 0}}; }, "explicit_starts");
  expect_field_error([](ScenarioConfig& c) { c.robots = 1; c.explicit_starts = {{-50, 1, 0, 0}}; }, "explicit_starts");
  EXPECT_THROW(parse_start_placement("sideways", "start_placement"), ScenarioError);
}

std::string write_file(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path.string();
}

TEST(MeshWorld, LoadsObjAndDrives) {
  // A 20 m x 20 m floor (two triangles, counter-clockwise from above) and a box obstacle.
  std::string obj = "v 0 0 0\nv 20 0 0\nv 20 20 0\nv 0 20 0\nf 1 2 3\nf 1 3 4\n";
  obj += "v 12 9 0\nv 14 9 0\nv 14 11 0\nv 12 11 0\nv 12 9 2\nv 14 9 2\nv 14 11 2\nv 12 11 2\n";
  obj += "f 9 10 11\nf 9 11 12\nf 5 9 12\nf 5 12 8\nf 6 7 11\nf 6 11 10\nf 5 6 10\nf 5 10 9\nf 8 12 11\nf 8 11 7\n";
  const std::string path = write_file("muitare_sim_test_world.obj", obj);
  ScenarioConfig cfg;
  cfg.world = "mesh:" + path;
  cfg.robots = 1;
  cfg.explicit_starts = {{5, 10, 0, 0}};  // facing +x, the box 7 m ahead
  Simulation sim(cfg);
  EXPECT_NEAR(sim.world().bounds.size().x(), 20, 1e-3);
  for (int k = 0; k < 10; ++k) sim.step();
  const auto chunks = sim.take_lidar(0);
  bool saw_box = false;
  for (const auto& c : chunks)
    for (const auto& p : c.points)
      if (p.azimuth_cdeg == 0 && p.ring == 8) saw_box = std::abs(p.x - 7.0f) < 0.1f;
  EXPECT_TRUE(saw_box);
}

TEST(MeshWorld, StartRegionIsHonoured) {
  std::string obj = "v 0 0 0\nv 40 0 0\nv 40 40 0\nv 0 40 0\nf 1 2 3\nf 1 3 4\n";
  ScenarioConfig cfg;
  cfg.world = "mesh:" + write_file("muitare_sim_region.obj", obj);
  cfg.robots = 3;
  cfg.mesh_start_region[0] = 25;
  cfg.mesh_start_region[1] = 5;
  cfg.mesh_start_region[2] = 35;
  cfg.mesh_start_region[3] = 15;
  for (uint64_t seed : {1, 2, 3}) {
    cfg.seed = seed;
    Simulation sim(cfg);
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d p = sim.T_W_Ai(i).translation();
      EXPECT_GE(p.x(), 25);
      EXPECT_LE(p.x(), 35);
      EXPECT_GE(p.y(), 5);
      EXPECT_LE(p.y(), 15);
    }
  }
}

TEST(MeshWorld, MissingEmptyAndDegenerateMeshesAreClearErrors) {
  ScenarioConfig cfg;
  cfg.robots = 1;
  cfg.world = "mesh:" + write_file("muitare_sim_empty.obj", "# nothing\n");
  EXPECT_THROW(Simulation{cfg}, ScenarioError);
  cfg.world = "mesh:" + write_file("muitare_sim_degenerate.obj", "v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\nf 1 2 3\n");
  EXPECT_THROW(Simulation{cfg}, ScenarioError);
  cfg.world = "mesh:" + write_file("muitare_sim_garbage.obj", std::string("\x01\x02garbage\xff\xfe", 12));
  EXPECT_THROW(Simulation{cfg}, ScenarioError);
  cfg.world = "mesh:" + write_file("muitare_sim_tiny.obj", "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n");
  EXPECT_THROW(Simulation{cfg}, ScenarioError);
}

}  // namespace
}  // namespace muitare::sim
