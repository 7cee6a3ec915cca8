muitare_test(test_shared_bus
  SOURCES address_test.cpp frame_text_test.cpp frame_timing_test.cpp mem_bus_test.cpp userspace_bus_test.cpp
  LIBS muitare_bus)
muitare_test(test_shared_bus_socketcan
  SOURCES socketcan_test.cpp
  LIBS muitare_bus)
