muitare_test(merge_unit_test
  SOURCES inner_connection_test.cpp scan_context_test.cpp sequence_matching_test.cpp submap_graph_test.cpp
    precision_recall_test.cpp free_space_check_test.cpp contradiction_sprt_test.cpp transform_ambiguity_test.cpp
  LIBS muitare_merge)
muitare_test(merge_engine_test SOURCES merge_engine_test.cpp merge_state_machine_test.cpp merge_cycle_test.cpp
    merge_redetection_test.cpp merge_verification_path_test.cpp overlap_refinement_test.cpp
  LIBS muitare_merge)
add_executable(bench-merge bench_merge.cpp)
target_link_libraries(bench-merge PRIVATE muitare_merge muitare_cloud_file)
if(TARGET muitare_merge_replay)
  muitare_test(merge_replay_test SOURCES merge_replay_test.cpp LIBS muitare_merge_replay)
endif()
