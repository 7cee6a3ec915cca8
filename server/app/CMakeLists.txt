# server/app: the server main loop as a library (used in-process by simulation runs and by muitare-server).
add_library(muitare_server STATIC strategy.cpp server.cpp)
target_link_libraries(muitare_server PUBLIC muitare_link muitare_mapping muitare_merge muitare_explore muitare_report Eigen3::Eigen)
