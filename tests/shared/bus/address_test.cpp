#include "shared/bus/address.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <string>

namespace muitare::bus {
namespace {

TEST(BusAddress, ParsesTheThreeSchemes) {
  BusAddress a;
  ErrorText e;
  ASSERT_EQ(parse_bus_address("socketcan:vcan0", a, &e), Status::kOk) << e.c_str();
  EXPECT_EQ(a.kind, BusKind::kSocketCan);
  EXPECT_STREQ(a.name, "vcan0");
  ASSERT_EQ(parse_bus_address("bus:muitare", a, &e), Status::kOk) << e.c_str();
  EXPECT_EQ(a.kind, BusKind::kUserspace);
  EXPECT_STREQ(a.name, "muitare");
  ASSERT_EQ(parse_bus_address("mem:", a, &e), Status::kOk) << e.c_str();
  EXPECT_EQ(a.kind, BusKind::kMem);
  EXPECT_STREQ(a.name, "");
  EXPECT_STREQ(iface_label(a), "mem");
  ASSERT_EQ(parse_bus_address("mem:sim-1", a, &e), Status::kOk) << e.c_str();
  EXPECT_STREQ(iface_label(a), "sim-1");
}

struct Bad {
  const char* text;
  const char* says;  // a piece of the message a user needs to see
};

TEST(BusAddress, RejectsMalformedWithAReason) {
  const Bad cases[] = {
      {"", "no known scheme"},
      {"vcan0", "no known scheme"},
      {"can:vcan0", "no known scheme"},
      {"SOCKETCAN:vcan0", "no known scheme"},
      {"socketcan:", "needs a name"},
      {"bus:", "needs a name"},
      {"socketcan:averyveryverylongname", "at most 15"},
      {"bus:has space", "0x20"},
      {"bus:a/b", "0x2f"},
      {"socketcan:vcan0\n", "0x0a"},
      {"bus:..", "not a usable name"},
  };
  for (const Bad& c : cases) {
    BusAddress a;
    ErrorText e;
    EXPECT_EQ(parse_bus_address(c.text, a, &e), Status::kInvalidArgument) << c.text;
    EXPECT_NE(std::strstr(e.c_str(), c.says), nullptr) << c.text << " -> " << e.c_str();
  }
}

TEST(BusAddress, EmbeddedNulAndLongInputAreRejected) {
  BusAddress a;
  const std::string with_nul("bus:ab\0cd", 9);
  EXPECT_EQ(parse_bus_address(with_nul, a, nullptr), Status::kInvalidArgument);
  const std::string long_name = "bus:" + std::string(64, 'x');
  EXPECT_EQ(parse_bus_address(long_name, a, nullptr), Status::kInvalidArgument);
  const std::string max_name = "bus:" + std::string(63, 'x');
  EXPECT_EQ(parse_bus_address(max_name, a, nullptr), Status::kOk);
  EXPECT_EQ(std::strlen(a.name), 63u);
}

TEST(BusAddress, RandomBytesNeverCrash) {
  uint64_t state = 99;
  for (int i = 0; i < 20000; ++i) {
    std::string text = (i % 3 == 0) ? "bus:" : (i % 3 == 1) ? "socketcan:" : "";
    const size_t n = (state >> 60) + 1;
    for (size_t k = 0; k < n; ++k) {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      text += static_cast<char>(state >> 56);
    }
    BusAddress a;
    ErrorText e;
    if (parse_bus_address(text, a, &e) == Status::kOk) {
      EXPECT_LT(std::strlen(a.name), sizeof(a.name));
    } else {
      EXPECT_GT(std::strlen(e.c_str()), 0u);
    }
  }
}

}  // namespace
}  // namespace muitare::bus
