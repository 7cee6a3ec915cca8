# tests/hil: the hardware-in-loop processes under bad input (restarts, floods, garbage) and the whole
# `make hil` run (tools/hil/run) made short enough for CI.
find_package(nlohmann_json 3 REQUIRED)
muitare_test(test_hil_robustness
  SOURCES bus_reconnect_test.cpp robustness_test.cpp
  LIBS muitare_bus muitare_protocol nlohmann_json::nlohmann_json)
add_dependencies(test_hil_robustness muitare-canbus muitare-server muitare-agent)

# The whole run: userspace bus (vcan0 is not guaranteed), `make hil`'s defaults (campus-patch, 3 robots
# released near each other, seed 4, 120 s, lidar at 360 columns) with all its checks, RUN_SERIAL: a
# real-time run that CI's `ctest -j2` would otherwise put beside the heaviest tests on 2 cores.
# At least one merge is required (session 7, docs/hil.md): 9 of 10 make-hil runs of the verification-path
# fix merged (0 wrong; the tenth lost its only early true candidate, 5 degrees off, to the free-space
# check); sessions 5-6 merged in 8 of 10 (robots stalled together; a verifier circling between two
# waypoints; a verifier holding with nothing left to repeat). Also checked: a merge candidate within
# 1.5 m / 5 degrees of the truth (the offline replay of the run's can.log through the same engine), and
# no wrong merge. A run that fails only these overlap checks is run once more (below).
add_test(NAME hil_run
  COMMAND ${CMAKE_SOURCE_DIR}/tools/hil/run ${CMAKE_BINARY_DIR} --bus userspace --seconds 120
          --out ${CMAKE_BINARY_DIR}/hil-runs --name ctest --min-merges 1 --min-correct-candidates 1
          --overlap-retries 1)
# One more run, only when a run failed nothing but the checks that need an overlap driven and found within
# 120 s (the correct candidate): which robots meet when is real-time timing (session 5: 2 of 21 runs had two
# robots pressed together head-on; a CI run of 31873e0 had one candidate, 1.69 m / 5.1 deg off, docs/hil.md).
# A wrong merge, a dead or unclean process, a missing report or no progress fail at once.
set_tests_properties(hil_run PROPERTIES LABELS "hil" TIMEOUT 480 RUN_SERIAL TRUE)

# SocketCAN re-open after the interface is deleted and created again: skipped without kernel CAN, run for
# real in the vcan VM (tools/vcan-vm/run runs every program in BUILD/vm-tests).
muitare_test(test_hil_socketcan_reopen SOURCES socketcan_reopen_test.cpp LIBS muitare_bus)
if(NOT MUITARE_SAN)
  add_executable(vm_socketcan_reopen_test socketcan_reopen_test.cpp)
  target_link_libraries(vm_socketcan_reopen_test PRIVATE muitare_bus GTest::gtest GTest::gtest_main Threads::Threads)
  target_link_options(vm_socketcan_reopen_test PRIVATE -static)
  set_target_properties(vm_socketcan_reopen_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/vm-tests)
endif()
