muitare_test(test_shared_bus
  SOURCES address_test.cpp frame_text_test.cpp frame_timing_test.cpp mem_bus_test.cpp userspace_bus_test.cpp
  LIBS muitare_bus)
muitare_test(test_shared_bus_socketcan
  SOURCES socketcan_test.cpp
  LIBS muitare_bus)

# A statically linked copy of the SocketCAN tests for the vcan VM: tools/vcan-vm/run boots a real
# kernel and runs every program in build/vm-tests/ there (ctest: vcan_vm). Sanitizer builds cannot
# link statically, so the VM test is skipped there.
if(NOT MUITARE_SAN)
  add_executable(vm_socketcan_test socketcan_test.cpp)
  target_link_libraries(vm_socketcan_test PRIVATE muitare_bus GTest::gtest GTest::gtest_main Threads::Threads)
  target_link_options(vm_socketcan_test PRIVATE -static)
  set_target_properties(vm_socketcan_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/vm-tests)
endif()

# Our ISO-TP against the kernel's CAN_ISOTP (needs the protocol library; skips without CAN).
if(TARGET muitare_protocol)
  muitare_test(test_shared_bus_isotp_kernel SOURCES isotp_kernel_interop_test.cpp LIBS muitare_bus muitare_protocol)
  if(NOT MUITARE_SAN)
    add_executable(vm_isotp_kernel_test isotp_kernel_interop_test.cpp)
    target_link_libraries(vm_isotp_kernel_test PRIVATE muitare_bus muitare_protocol GTest::gtest GTest::gtest_main
                                                        Threads::Threads)
    target_link_options(vm_isotp_kernel_test PRIVATE -static)
    set_target_properties(vm_isotp_kernel_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/vm-tests)
  endif()
endif()

