# tests/hil: the hardware-in-loop processes under bad input (restarts, floods, garbage) and the whole
# `make hil` run (tools/hil/run) made short enough for CI.
find_package(nlohmann_json 3 REQUIRED)
muitare_test(test_hil_robustness
  SOURCES bus_reconnect_test.cpp robustness_test.cpp
  LIBS muitare_bus muitare_protocol nlohmann_json::nlohmann_json)
add_dependencies(test_hil_robustness muitare-canbus muitare-server muitare-agent)

# The whole run: userspace bus (vcan0 is not guaranteed), `make hil`'s defaults (campus-patch, 3 robots
# released near each other, seed 4, 90 s) with all its checks but the merge count. Measured (docs/hil.md):
# the first merge of a run came at 26-69 s in 5 of 5 90 s runs, but the clean-clone CI run of session 3
# had none in 90 s (99.4 % explored, correct candidates still verifying): in real time the merge time
# varies too much for a gate, so CI prints the merges (INFO line) and `make hil` checks them.
add_test(NAME hil_run
  COMMAND ${CMAKE_SOURCE_DIR}/tools/hil/run ${CMAKE_BINARY_DIR} --bus userspace --seconds 90
          --out ${CMAKE_BINARY_DIR}/hil-runs --name ctest --min-merges 0)
set_tests_properties(hil_run PROPERTIES LABELS "hil" TIMEOUT 180)

# SocketCAN re-open after the interface is deleted and created again: skipped without kernel CAN, run for
# real in the vcan VM (tools/vcan-vm/run runs every program in BUILD/vm-tests).
muitare_test(test_hil_socketcan_reopen SOURCES socketcan_reopen_test.cpp LIBS muitare_bus)
if(NOT MUITARE_SAN)
  add_executable(vm_socketcan_reopen_test socketcan_reopen_test.cpp)
  target_link_libraries(vm_socketcan_reopen_test PRIVATE muitare_bus GTest::gtest GTest::gtest_main Threads::Threads)
  target_link_options(vm_socketcan_reopen_test PRIVATE -static)
  set_target_properties(vm_socketcan_reopen_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/vm-tests)
endif()
