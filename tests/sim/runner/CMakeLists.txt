muitare_test(test_sim_runner SOURCES sim_run_test.cpp LIBS muitare_runner TIMEOUT 900)
muitare_test(test_sim_runner_parts SOURCES stuck_detector_test.cpp path_tap_test.cpp LIBS muitare_runner)
muitare_test(test_sim_runner_faults SOURCES run_faults_test.cpp LIBS muitare_runner TIMEOUT 600)
