cmake_minimum_required(VERSION 3.25)
# ccache when present: several build trees (build, build-san, per-developer trees) share compiled
# objects; CCACHE_BASEDIR makes the cache keys independent of the tree's absolute path.
find_program(MUITARE_CCACHE ccache)
if(MUITARE_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR} ${MUITARE_CCACHE})
  set(CMAKE_C_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR} ${MUITARE_CCACHE})
endif()
project(muitare CXX C)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(MUITARE_SAN "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

# Strict warnings everywhere; -ffp-contract=off so host and MCU builds give bit-identical floats.
add_compile_options(-Wall -Wextra -Werror -ffp-contract=off)
if(MUITARE_SAN)
  # vptr checks need RTTI, which the embedded libraries (-fno-rtti) do not have.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# Embedded-style code (shared/, firmware/) builds without exceptions and RTTI.
set(MUITARE_EMBEDDED_FLAGS -fno-exceptions -fno-rtti)

include_directories(${CMAKE_SOURCE_DIR})

find_package(GTest REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 QUIET NO_MODULE)
enable_testing()
include(GoogleTest)
include(cmake/muitare.cmake)

# Reference data beside the checkout (../shared/data); tests that need it skip with a message when absent.
set(MUITARE_REFERENCE_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Folder holding the public reference data (mtsp, lidar-pair)")

# Each part owns its CMakeLists.txt; a part appears here once it exists.
foreach(part shared firmware server sim tools)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
if(EXISTS ${CMAKE_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()
