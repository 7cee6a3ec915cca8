muitare_test(test_sim_physics SOURCES physics_test.cpp LIBS muitare_sim)
