# muitare-mtsp: TSPLIB min-max mTSP front end of the routing solver (JSON on stdout).
find_package(nlohmann_json 3 REQUIRED)
add_executable(muitare-mtsp main.cpp)
target_link_libraries(muitare-mtsp PRIVATE muitare_routing muitare_routing_tsplib nlohmann_json::nlohmann_json)
