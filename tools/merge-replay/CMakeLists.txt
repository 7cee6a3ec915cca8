# muitare-merge: offline replay of a candump log through the link and the merge engine.
find_package(nlohmann_json 3 REQUIRED)
add_library(muitare_merge_replay STATIC replay.cpp truth.cpp)
target_link_libraries(muitare_merge_replay PUBLIC muitare_merge muitare_link muitare_bus muitare_report muitare_server_cli PRIVATE nlohmann_json::nlohmann_json)
add_executable(muitare-merge main.cpp)
target_link_libraries(muitare-merge PRIVATE muitare_merge_replay muitare_report nlohmann_json::nlohmann_json)
# The true start poses of a simulation scenario, for `muitare-merge --truth` on a simulation run's log.
if(TARGET muitare_sim)
  add_executable(muitare-merge-truth sim_truth_main.cpp)
  target_link_libraries(muitare-merge-truth PRIVATE muitare_sim nlohmann_json::nlohmann_json)
endif()
