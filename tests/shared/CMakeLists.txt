muitare_test(test_shared_core
  SOURCES core/fixed_vector_test.cpp core/ring_buffer_test.cpp core/pool_test.cpp core/result_test.cpp
  LIBS muitare_shared_core)

# The other rooms of shared/ (protocol, bus) have their own folders with a CMakeLists.txt each.
muitare_add_subfolders()
