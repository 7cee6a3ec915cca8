muitare_test(test_sim_odometry SOURCES drift_model_test.cpp LIBS muitare_sim)
