// Shared by the fuzz targets: one entry point each (LLVMFuzzerTestOneInput), seed inputs, and a check
// that stops the process on a broken property (libFuzzer reports it as a crash, ctest as a failure).
//
// Built two ways: with clang -fsanitize=fuzzer by tools/run-fuzz (MUITARE_LIBFUZZER defined), and with
// g++ into a ctest binary that feeds a deterministic batch of random and mutated inputs (batch_test.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#define FUZZ_CHECK(cond)                                                        \
  do {                                                                          \
    if (!(cond)) {                                                              \
      std::fprintf(stderr, "fuzz property failed: %s (%s:%d)\n", #cond, __FILE__, __LINE__); \
      std::abort();                                                             \
    }                                                                           \
  } while (0)

namespace muitare::fuzz {
using Bytes = std::vector<uint8_t>;
// Valid inputs of the target, so mutations reach past the CRC and length checks.
std::vector<Bytes> seeds();
}  // namespace muitare::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

#ifdef MUITARE_LIBFUZZER
#include <string>
// libFuzzer calls this before it reads the corpus: write the seeds into $MUITARE_FUZZ_SEED_DIR.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* dir = std::getenv("MUITARE_FUZZ_SEED_DIR");
  if (dir == nullptr) return 0;
  int i = 0;
  for (const auto& s : muitare::fuzz::seeds()) {
    const std::string path = std::string(dir) + "/seed-" + std::to_string(i++);
    if (FILE* f = std::fopen(path.c_str(), "wb")) {
      std::fwrite(s.data(), 1, s.size(), f);
      std::fclose(f);
    }
  }
  return 0;
}
#endif
