# Routing solver tests (server/routing) and the muitare-mtsp command's end-to-end test.
# The env vars from muitare_test() are the first choice; the compile-time paths below are a fallback
# for running the test binaries by hand, outside ctest.
muitare_test(test_server_routing
  SOURCES mdvrp_test.cpp search_test.cpp tsplib_test.cpp
  LIBS muitare_routing muitare_routing_tsplib)
target_compile_definitions(test_server_routing PRIVATE
  MUITARE_ROUTING_TEST_DATA="${MUITARE_REFERENCE_DATA}")

find_package(nlohmann_json 3 REQUIRED)
muitare_test(test_mtsp_cli
  SOURCES mtsp_cli_test.cpp
  LIBS muitare_routing_tsplib nlohmann_json::nlohmann_json)
add_dependencies(test_mtsp_cli muitare-mtsp)
target_compile_definitions(test_mtsp_cli PRIVATE
  MUITARE_ROUTING_TEST_DATA="${MUITARE_REFERENCE_DATA}"
  MUITARE_MTSP_BINARY="$<TARGET_FILE:muitare-mtsp>")
