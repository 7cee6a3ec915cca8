# sim/runner: a server-only simulation run (simulator + firmware cores + server on the in-process bus).
add_library(muitare_runner STATIC sim_run.cpp run_command.cpp path_tap.cpp stuck_detector.cpp)
target_link_libraries(muitare_runner PUBLIC muitare_sim muitare_server muitare_firmware muitare_bus muitare_report)
