# server/merge: place recognition (Scan Context + ring-key k-d tree), sequence matching, inner connection
# (paper eq. 1-3), sub-map graph, and the adaptive merge engine with its baselines.
add_library(muitare_merge STATIC
  scan_context.cpp ring_key_index.cpp sequence_matching.cpp submap_graph.cpp merge_engine.cpp precision_recall.cpp
  transform_checks.cpp free_space_check.cpp overlap_refinement.cpp transform_ambiguity.cpp)
target_link_libraries(muitare_merge PUBLIC muitare_mapping muitare_registration Eigen3::Eigen)
