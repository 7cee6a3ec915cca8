# tests/sim mirrors sim/: one folder (and one test binary) per responsibility, plus whole-simulation tests.
muitare_test(test_sim_simulation SOURCES simulation_test.cpp LIBS muitare_sim)
file(GLOB parts LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${parts})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
