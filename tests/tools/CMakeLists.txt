# Tests of the CAN tools (tools/canbus, tools/candump, tools/cansend, tools/vcan-vm).

muitare_test(test_tools_can SOURCES can_tools_test.cpp LIBS muitare_bus)
add_dependencies(test_tools_can muitare-canbus muitare-candump muitare-cansend)
if(TARGET muitare_protocol)  # candump's decoded column, checked with a real catalog frame
  target_link_libraries(test_tools_can PRIVATE muitare_protocol)
  target_compile_definitions(test_tools_can PRIVATE MUITARE_TEST_DESCRIBE=1)
endif()

# Real vcan: the SocketCAN tests in a QEMU VM with Debian's kernel (or natively where vcan exists).
# Exit status 77 (no qemu, no busybox-static, no kernel download) counts as skipped.
# Not in sanitizer builds: their test programs cannot be linked statically (see tests/shared/bus).
if(NOT MUITARE_SAN)
  add_test(NAME vcan_vm COMMAND ${CMAKE_SOURCE_DIR}/tools/vcan-vm/run ${CMAKE_BINARY_DIR})
  set_tests_properties(vcan_vm PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400 LABELS "tools")
endif()
muitare_add_subfolders()
