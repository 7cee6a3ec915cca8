# muitare-merge: offline replay of a candump log through the link and the merge engine.
find_package(nlohmann_json 3 REQUIRED)
add_library(muitare_merge_replay STATIC replay.cpp)
target_link_libraries(muitare_merge_replay PUBLIC muitare_merge muitare_link muitare_bus)
add_executable(muitare-merge main.cpp)
target_link_libraries(muitare-merge PRIVATE muitare_merge_replay nlohmann_json::nlohmann_json)
