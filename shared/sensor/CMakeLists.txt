# shared/sensor/: sensor packet formats (Velodyne VLP-16) and the scan assembly the agent runs on them.
# Embedded style: no heap, no exceptions, no RTTI.
add_library(muitare_sensor STATIC vlp16.cpp vlp16_scan_assembler.cpp)
muitare_embedded(muitare_sensor)
target_link_libraries(muitare_sensor PUBLIC muitare_shared_core)

# bench-vlp16: host figures per packet (decode, assembly, encode).
add_executable(bench-vlp16 bench/bench_vlp16.cpp)
target_link_libraries(bench-vlp16 PRIVATE muitare_sensor)
