# sim/hil: the simulator as the robots' hardware (`muitare-sim hil`): drive controller CAN nodes, VLP-16
# lidar packets over UDP, real-time pacing, ground truth for the server's report.
find_package(nlohmann_json 3 REQUIRED)

# The simulator's lidar as VLP-16 packets (H1's files: vlp16_emitter.*).
add_library(muitare_sim_vlp16 STATIC vlp16_emitter.cpp)
target_link_libraries(muitare_sim_vlp16 PUBLIC muitare_sim muitare_sensor)

add_library(muitare_sim_hil STATIC
  drive_node.cpp
  imu_model.cpp
  drive_bus.cpp
  simulated_hardware.cpp
  realtime_pacer.cpp
  ground_truth_log.cpp
  hil_run.cpp
  lidar_output_factory.cpp
)
target_link_libraries(muitare_sim_hil PUBLIC muitare_sim muitare_sim_vlp16 muitare_bus muitare_protocol PRIVATE nlohmann_json::nlohmann_json)

# The `hil` subcommand of muitare-sim (sim/cli/hil_command.cpp) needs this library, so it joins here.
target_sources(muitare-sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../cli/hil_command.cpp)
target_link_libraries(muitare-sim PRIVATE muitare_sim_hil)

add_executable(bench-hil bench/bench_hil.cpp)
target_link_libraries(bench-hil PRIVATE muitare_sim_hil)
