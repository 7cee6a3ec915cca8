# Fuzz targets (libFuzzer entry points), run here with g++ over a deterministic batch; tools/run-fuzz
# builds the same files with clang -fsanitize=fuzzer and fuzzes them for a bounded time.
foreach(target keyframe path messages isotp)
  muitare_test(test_fuzz_${target} SOURCES fuzz_${target}.cpp batch_test.cpp LIBS muitare_protocol)
endforeach()
# The VLP-16 packet decoder and scan assembly (shared/sensor).
muitare_test(test_fuzz_vlp16 SOURCES fuzz_vlp16.cpp batch_test.cpp LIBS muitare_sensor)
