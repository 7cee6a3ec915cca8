# bench-routing: solver gap to best-known min-max mTSP values (make bench).
add_executable(bench-routing bench_routing.cpp)
target_link_libraries(bench-routing PRIVATE muitare_routing muitare_routing_tsplib)
