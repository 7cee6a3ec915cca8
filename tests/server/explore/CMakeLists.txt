add_library(muitare_explore_testworld STATIC synthetic_world.cpp)
target_link_libraries(muitare_explore_testworld PUBLIC muitare_explore)

muitare_test(test_server_explore
  SOURCES world_model_test.cpp graph_test.cpp incremental_nav_graph_test.cpp footprint_test.cpp coverage_test.cpp
          bad_input_test.cpp completion_rule_test.cpp
          exploration_test.cpp
  LIBS muitare_explore_testworld)

# bench-explore: planner runtime per call on a large synthetic world (make bench).
add_executable(bench-explore bench/bench_explore.cpp)
target_link_libraries(bench-explore PRIVATE muitare_explore_testworld)

# End to end with the simulator and oracle transforms: completion at >= 95 % explored (about 30 s).
muitare_test(test_server_explore_oracle SOURCES oracle_run_test.cpp LIBS muitare_runner TIMEOUT 600)
# Multi-level traversability on the simulator's garage (its mesh, ray caster and lidar geometry).
muitare_test(test_server_explore_garage SOURCES garage_ramp_test.cpp LIBS muitare_explore muitare_sim)
# Cell layers aligned to floors: the layer table, floors in scans, the planner on two stacked floors.
muitare_test(test_server_explore_floors SOURCES floor_layers_test.cpp LIBS muitare_explore_testworld)
# Teammates and blocked stretches as temporary obstacles: the cost overlay and the planner on a corridor loop.
muitare_test(test_server_explore_keep_out SOURCES keep_out_test.cpp LIBS muitare_explore_testworld)
