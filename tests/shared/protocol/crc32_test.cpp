#include "shared/protocol/crc32.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cstring>
#include <random>
#include <vector>

namespace muitare::protocol {
namespace {

TEST(Crc32, CheckValue) {
  const char* s = "123456789";
  EXPECT_EQ(crc32(reinterpret_cast<const uint8_t*>(s), std::strlen(s)), 0xCBF43926u);
  EXPECT_EQ(crc32(nullptr, 0), 0u);
}

TEST(Crc32, MatchesZlibAndChains) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> d(rng() % 5000);
    for (auto& b : d) b = static_cast<uint8_t>(rng());
    const uint32_t ours = crc32(d.data(), d.size());
    const uLong theirs = ::crc32(0L, d.data(), static_cast<uInt>(d.size()));
    ASSERT_EQ(ours, static_cast<uint32_t>(theirs));
    const size_t cut = d.empty() ? 0 : rng() % d.size();
    EXPECT_EQ(crc32(d.data() + cut, d.size() - cut, crc32(d.data(), cut)), ours);
  }
}

}  // namespace
}  // namespace muitare::protocol
