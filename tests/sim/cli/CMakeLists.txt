muitare_test(test_sim_cli SOURCES flags_test.cpp ${CMAKE_SOURCE_DIR}/sim/cli/flags.cpp LIBS muitare_sim)
