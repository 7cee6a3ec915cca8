add_library(muitare_explore_testworld STATIC synthetic_world.cpp)
target_link_libraries(muitare_explore_testworld PUBLIC muitare_explore)

muitare_test(test_server_explore
  SOURCES exploration_test.cpp
  LIBS muitare_explore_testworld)
