muitare_test(test_sim_lidar SOURCES lidar_test.cpp LIBS muitare_sim)
