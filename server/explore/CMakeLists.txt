# TARE-style exploration planner of one sub-map (world model, traversability, roadmap, local and global
# planners). Pure algorithm core: no I/O, no threads.
add_library(muitare_explore
  submap_planner.cpp
  world/world_model.cpp
  world/floor_layers.cpp
  world/grid_alignment.cpp
  graph/graph.cpp
  graph/nav_graph.cpp
  graph/incremental_nav_graph.cpp
  graph/keep_out.cpp
  local/occlusion_grid.cpp
  local/set_cover.cpp
  local/open_path_tsp.cpp
  local/local_planner.cpp
  global/global_planner.cpp
  progress/visit_ledger.cpp)
target_include_directories(muitare_explore PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(muitare_explore PUBLIC Eigen3::Eigen muitare_routing)
