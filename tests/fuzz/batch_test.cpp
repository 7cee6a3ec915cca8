// Runs a fuzz target's entry point (linked in) over a deterministic batch in the normal g++ build:
// the seeds, every truncation of each seed, random byte and bit mutations of the seeds, and random
// inputs. A broken property aborts the process, which ctest reports as a failure.
#include <gtest/gtest.h>

#include <random>

#include "tests/fuzz/fuzz_support.hpp"

namespace {

TEST(FuzzBatch, SeedsTruncationsMutationsAndRandomInputs) {
  const auto seeds = muitare::fuzz::seeds();
  ASSERT_FALSE(seeds.empty());
  std::mt19937 rng(12345);
  size_t runs = 0;
  for (const auto& s : seeds) {
    for (size_t n = 0; n <= s.size(); ++n, ++runs) LLVMFuzzerTestOneInput(s.data(), n);
  }
  for (int i = 0; i < 20000; ++i, ++runs) {
    muitare::fuzz::Bytes b = seeds[rng() % seeds.size()];
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !b.empty(); ++e) {
      const size_t at = rng() % b.size();
      switch (rng() % 4) {
        case 0: b[at] ^= static_cast<uint8_t>(1u << (rng() % 8)); break;
        case 1: b[at] = static_cast<uint8_t>(rng()); break;
        case 2: b.insert(b.begin() + static_cast<long>(at), static_cast<uint8_t>(rng())); break;
        case 3: b.erase(b.begin() + static_cast<long>(at)); break;
      }
    }
    LLVMFuzzerTestOneInput(b.data(), b.size());
  }
  for (int i = 0; i < 5000; ++i, ++runs) {
    muitare::fuzz::Bytes b(rng() % 600);
    for (auto& x : b) x = static_cast<uint8_t>(rng());
    LLVMFuzzerTestOneInput(b.data(), b.size());
  }
  EXPECT_GT(runs, 25000u);
}

}  // namespace
