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
  physics/physics_world.cpp
  odometry/drift_model.cpp
  metrics/explored_volume.cpp
)
target_link_libraries(muitare_sim PUBLIC Eigen3::Eigen PRIVATE PkgConfig::ODE embree assimp::assimp PNG::PNG)
