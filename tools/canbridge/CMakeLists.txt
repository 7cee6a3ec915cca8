# tools/canbridge: muitare-canbridge, CAN frames between a bus and a UDP/TCP peer (cannelloni format).
# A host tool (exceptions allowed, none used); the core is a library for the tests and the bench.
add_library(muitare_canbridge STATIC
  bridge.cpp
  bridge_stats.cpp
  cannelloni_codec.cpp
  net_address.cpp
  tcp_link.cpp
  udp_link.cpp)
target_link_libraries(muitare_canbridge PUBLIC muitare_bus)

add_executable(muitare-canbridge main.cpp)
target_link_libraries(muitare-canbridge PRIVATE muitare_canbridge)

# bench-canbridge: frames/s and added latency over loopback (BENCH lines; see bench_canbridge.cpp).
add_executable(bench-canbridge bench_canbridge.cpp)
target_link_libraries(bench-canbridge PRIVATE muitare_canbridge Threads::Threads)
