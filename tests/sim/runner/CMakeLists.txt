muitare_test(test_sim_runner SOURCES sim_run_test.cpp LIBS muitare_runner TIMEOUT 900)
