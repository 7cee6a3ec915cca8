# Min-max multi-depot routing solver: stand-alone, no dependency on the rest of the server.
add_library(muitare_routing mdvrp.cpp)
target_include_directories(muitare_routing PUBLIC ${CMAKE_SOURCE_DIR})
