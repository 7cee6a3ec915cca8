# Helpers shared by every part's CMakeLists.txt.

# muitare_test(<name> SOURCES <files...> LIBS <targets...>)
# A GoogleTest executable registered test by test with ctest (label = the folder under tests/).
function(muitare_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main Threads::Threads)
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  file(RELATIVE_PATH rel ${CMAKE_SOURCE_DIR}/tests ${CMAKE_CURRENT_SOURCE_DIR})
  # The environment goes through the test executor: gtest_discover_tests keeps only the first entry of
  # an ENVIRONMENT list, and every test binary (discovery and runs) starts through the executor.
  set_target_properties(${name} PROPERTIES CROSSCOMPILING_EMULATOR
    "/usr/bin/env;MUITARE_SOURCE_DIR=${CMAKE_SOURCE_DIR};MUITARE_BUILD_DIR=${CMAKE_BINARY_DIR};MUITARE_REFERENCE_DATA=${MUITARE_REFERENCE_DATA}")
  gtest_discover_tests(${name}
    PROPERTIES LABELS "${rel}" TIMEOUT ${T_TIMEOUT}
    DISCOVERY_TIMEOUT 60)
endfunction()

# muitare_embedded(<target>): no exceptions, no RTTI (shared/ and firmware/ code).
function(muitare_embedded target)
  target_compile_options(${target} PRIVATE ${MUITARE_EMBEDDED_FLAGS})
endfunction()

# muitare_add_subfolders(): adds every folder below the current one that has a CMakeLists.txt, in name
# order. Each room owns its CMakeLists.txt and appears here as soon as it exists.
macro(muitare_add_subfolders)
  file(GLOB _muitare_subfolders LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
  foreach(_muitare_dir ${_muitare_subfolders})
    if(IS_DIRECTORY ${_muitare_dir} AND EXISTS ${_muitare_dir}/CMakeLists.txt)
      add_subdirectory(${_muitare_dir})
    endif()
  endforeach()
endmacro()
