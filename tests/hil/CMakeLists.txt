# tests/hil: the hardware-in-loop processes under bad input (restarts, floods, garbage) and the whole
# `make hil` run (tools/hil/run) made short enough for CI.
find_package(nlohmann_json 3 REQUIRED)
muitare_test(test_hil_robustness
  SOURCES bus_reconnect_test.cpp robustness_test.cpp
  LIBS muitare_bus muitare_protocol nlohmann_json::nlohmann_json)
add_dependencies(test_hil_robustness muitare-canbus muitare-server muitare-agent)

# The whole run, short: userspace bus (vcan0 is not guaranteed), about 60 s of exploration. Merges are
# printed, not checked: since the merge engine's uniqueness gate (Dec 14) no hardware-in-loop run of
# rooms or campus-patch merged within 90 s here (docs/hil.md); `make hil` keeps the check.
add_test(NAME hil_run
  COMMAND ${CMAKE_SOURCE_DIR}/tools/hil/run ${CMAKE_BINARY_DIR} --bus userspace --seconds 60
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
