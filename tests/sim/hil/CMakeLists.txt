# tests/sim/hil: the hardware-in-loop simulator (sim/hil): drive nodes, pacing, ground truth (unit), the
# drive nodes with the simulator on a MemBus, and `muitare-sim hil` as a process on a userspace bus.
find_package(nlohmann_json 3 REQUIRED)
muitare_test(test_sim_hil
  SOURCES drive_node_test.cpp realtime_pacer_test.cpp ground_truth_log_test.cpp simulated_hardware_test.cpp
          attitude_hil_test.cpp
  LIBS muitare_sim_hil nlohmann_json::nlohmann_json)
muitare_test(test_sim_hil_process
  SOURCES hil_command_test.cpp
  LIBS muitare_bus muitare_protocol nlohmann_json::nlohmann_json)
add_dependencies(test_sim_hil_process muitare-sim muitare-canbus)
