# Min-max multi-depot routing solver: stand-alone, no dependency on the rest of the server.
add_library(muitare_routing
  mdvrp.cpp
  problem_check.cpp
  route_set.cpp
  search_context.cpp
  local_search.cpp
  ruin_recreate.cpp
  exact_small.cpp
  iterated_search.cpp)
target_include_directories(muitare_routing PUBLIC ${CMAKE_SOURCE_DIR})
add_subdirectory(tsplib)
add_subdirectory(bench)
