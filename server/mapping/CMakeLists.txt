# server/mapping: keyframe store (segments per agent session) and the per-agent trajectory graph.
add_library(muitare_mapping STATIC keyframe_store.cpp)
target_link_libraries(muitare_mapping PUBLIC Eigen3::Eigen)
