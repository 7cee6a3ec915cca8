muitare_test(test_sim_world SOURCES world_test.cpp LIBS muitare_sim)
muitare_test(test_sim_start_poses SOURCES start_poses_test.cpp LIBS muitare_sim)
