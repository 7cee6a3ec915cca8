# TSPLIB reader (text in, coordinates out) for the muitare-mtsp command and the routing benchmark.
add_library(muitare_routing_tsplib tsplib.cpp)
target_include_directories(muitare_routing_tsplib PUBLIC ${CMAKE_SOURCE_DIR})
