muitare_test(test_shared_core
  SOURCES core/fixed_vector_test.cpp core/ring_buffer_test.cpp core/pool_test.cpp core/result_test.cpp
  LIBS muitare_shared_core)
