# Tests of muitare-canbridge (tools/canbridge): the cannelloni codec, and the tool itself on loopback.
muitare_test(test_tools_canbridge
  SOURCES cannelloni_codec_test.cpp bridge_process_test.cpp
  LIBS muitare_canbridge muitare_bus)
add_dependencies(test_tools_canbridge muitare-canbridge muitare-canbus)

# The bridge into the vcan VM (tools/vcan-vm/canbridge-check, ctest vcan_vm_canbridge): an echo that
# runs in the VM on a real vcan0 (statically linked, like the other VM programs) and its host peer.
if(NOT MUITARE_SAN)
  add_executable(canbridge-vm-echo vm_echo.cpp)
  target_link_libraries(canbridge-vm-echo PRIVATE muitare_bus)
  target_link_options(canbridge-vm-echo PRIVATE -static)
  add_executable(canbridge-vm-peer vm_peer.cpp)
  target_link_libraries(canbridge-vm-peer PRIVATE muitare_bus)
  add_test(NAME vcan_vm_canbridge COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-vm/canbridge-check ${CMAKE_BINARY_DIR})
  set_tests_properties(vcan_vm_canbridge PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400 LABELS "tools")
  add_test(NAME vcan_vm_canbridge_tcp COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-vm/canbridge-check ${CMAKE_BINARY_DIR} 1000 --tcp)
  set_tests_properties(vcan_vm_canbridge_tcp PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400 LABELS "tools")
endif()

# The HIL run with the agents in the VM on real vcan0 (tools/vcan-vm/hil), with the merge check (session 9,
# docs/hil.md: 10 of 10 runs merged, none wrong, first merges at 24-118 s): 150 s of simulated run (about
# 2.8 min wall with the boot), at least one merge and none wrong; the agents' safety layer on (the script's
# default: robots of unmerged sub-maps no longer press together); the run's processes and their scheduler autogroups raised by 10 nice levels (autogroups share the CPU
# between sessions, so without the group's nice the emulator got 33-44 % of a core beside other builds and
# the agents starved). One more run when only the overlap checks failed (which robots meet when is
# real-time timing); a wrong merge, a dead or unclean process, no progress fail at once. RUN_SERIAL: a
# real-time run beside CI's heaviest tests would starve.
if(NOT MUITARE_SAN AND TARGET muitare-agent AND TARGET muitare-sim AND TARGET muitare-server)
  add_test(NAME vcan_vm_hil
    COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-vm/hil ${CMAKE_BINARY_DIR} --seconds 150 --min-merges 1 --min-explored 0.2
            --priority 10 --overlap-retries 1 --out ${CMAKE_BINARY_DIR}/vm-hil-runs --name ctest)
  set_tests_properties(vcan_vm_hil PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 RUN_SERIAL TRUE LABELS "tools")
endif()
