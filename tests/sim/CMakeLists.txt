# tests/sim mirrors sim/: one folder (and one test binary) per responsibility, plus whole-simulation tests.
muitare_test(test_sim_simulation SOURCES simulation_test.cpp LIBS muitare_sim)
muitare_add_subfolders()
