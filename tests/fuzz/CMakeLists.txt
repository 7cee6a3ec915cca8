# Fuzz targets (libFuzzer entry points), run here with g++ over a deterministic batch; tools/run-fuzz
# builds the same files with clang -fsanitize=fuzzer and fuzzes them for a bounded time.
foreach(target keyframe path messages isotp)
  muitare_test(test_fuzz_${target} SOURCES fuzz_${target}.cpp batch_test.cpp LIBS muitare_protocol)
endforeach()
