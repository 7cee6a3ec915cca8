muitare_test(test_sim_world SOURCES world_test.cpp LIBS muitare_sim)
