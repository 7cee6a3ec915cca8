# bench-bus: bus throughput figures (BENCH lines; see main.cpp). Needs the protocol's ISO-TP.
if(TARGET muitare_protocol)
  add_executable(bench-bus main.cpp)
  target_link_libraries(bench-bus PRIVATE muitare_bus muitare_protocol Threads::Threads)
  muitare_embedded(bench-bus)  # no RTTI, like the libraries (UBSan vptr checks need matching typeinfo)
endif()
