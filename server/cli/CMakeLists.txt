# server/cli: muitare-server, the server main loop as a process on a CAN bus (hardware-in-loop runs).
# The pieces are a library so tests/hil can check them without a process.
add_library(muitare_server_cli STATIC
  agent_watch.cpp
  ground_truth.cpp
  loop_timing.cpp
  metered_port.cpp
  process_report.cpp
  server_options.cpp)
target_link_libraries(muitare_server_cli PUBLIC muitare_server muitare_report muitare_bus muitare_protocol)

add_executable(muitare-server main.cpp)
target_link_libraries(muitare-server PRIVATE muitare_server_cli)
