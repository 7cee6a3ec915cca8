# Fuzz targets (libFuzzer entry points), run here with g++ over a deterministic batch; tools/run-fuzz
# builds the same files with clang -fsanitize=fuzzer and fuzzes them for a bounded time.
foreach(target keyframe path messages isotp)
  muitare_test(test_fuzz_${target} SOURCES fuzz_${target}.cpp batch_test.cpp LIBS muitare_protocol)
endforeach()

# Until tests/shared/CMakeLists.txt adds its subfolders, the protocol tests are reached from here.
# Self-healing: as soon as that file globs its subfolders (or names protocol/), this does nothing.
file(READ ${CMAKE_SOURCE_DIR}/tests/shared/CMakeLists.txt _muitare_tests_shared)
if(NOT _muitare_tests_shared MATCHES "GLOB|protocol")
  add_subdirectory(${CMAKE_SOURCE_DIR}/tests/shared/protocol ${CMAKE_BINARY_DIR}/tests/shared/protocol)
endif()
