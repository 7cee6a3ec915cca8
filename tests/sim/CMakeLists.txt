muitare_test(test_sim_smoke SOURCES smoke_test.cpp LIBS muitare_sim)
