# sim/: the ODE simulator (worlds, vehicles, lidar, odometry, ground truth, metrics) and muitare-sim.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
find_package(embree 3 REQUIRED)
find_package(assimp REQUIRED)
find_package(PNG REQUIRED)

add_library(muitare_sim STATIC
  scenario_config.cpp
  simulation.cpp
  world/triangle_mesh.cpp
  world/small_worlds.cpp
  world/campus.cpp
  world/garage.cpp
  world/world_factory.cpp
  world/free_space.cpp
  world/start_poses.cpp
  lidar/ray_caster.cpp
  lidar/spinning_lidar.cpp
  lidar/two_lane_runner.cpp
  physics/physics_world.cpp
  odometry/drift_model.cpp
  metrics/explored_volume.cpp
  picture/top_view.cpp
  drivers/test_drivers.cpp
)
target_link_libraries(muitare_sim PUBLIC Eigen3::Eigen PkgConfig::ODE Threads::Threads PRIVATE embree assimp::assimp PNG::PNG)

# The server-only simulation run (sim/runner/, owned by the integration) joins the simulator with the
# firmware and the server; muitare-sim's `run` subcommand lives there.
add_subdirectory(runner)
add_executable(muitare-sim cli/main.cpp cli/flags.cpp cli/world_command.cpp cli/drive_command.cpp)
target_link_libraries(muitare-sim PRIVATE muitare_sim muitare_runner)

add_executable(bench-sim bench/bench_sim.cpp)
target_link_libraries(bench-sim PRIVATE muitare_sim)

# Hardware-in-loop (sim/hil/, issue #8): its CMakeLists.txt adds the `hil` subcommand to muitare-sim.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/hil/CMakeLists.txt)
  add_subdirectory(hil)
endif()
