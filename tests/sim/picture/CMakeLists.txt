muitare_test(test_sim_picture SOURCES top_view_test.cpp LIBS muitare_sim)
