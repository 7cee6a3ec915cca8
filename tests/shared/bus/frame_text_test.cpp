#include "shared/bus/text/frame_text.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <string>

namespace muitare::bus {
namespace {

can::Frame parse_ok(const char* text) {
  can::Frame f{};
  ErrorText e;
  EXPECT_EQ(parse_frame_text(text, f, &e), Status::kOk) << text << ": " << e.c_str();
  return f;
}

std::string format(const can::Frame& f) {
  char buf[kFrameTextMax];
  format_frame_text(f, buf, sizeof(buf));
  return buf;
}

TEST(FrameText, ClassicStandard) {
  const can::Frame f = parse_ok("123#DEADBEEF");
  EXPECT_EQ(f.can_id, 0x123u);
  EXPECT_EQ(f.len, 4);
  EXPECT_FALSE(can::is_fd(f));
  EXPECT_EQ(f.data[0], 0xDE);
  EXPECT_EQ(f.data[3], 0xEF);
  EXPECT_EQ(format(f), "123#DEADBEEF");
}

TEST(FrameText, ClassicExtendedWithSeparators) {
  const can::Frame f = parse_ok("1F334455#11.22.33.44.55.66.77.88");
  EXPECT_EQ(f.can_id, 0x1F334455u | CAN_EFF_FLAG);
  EXPECT_EQ(f.len, 8);
  EXPECT_EQ(format(f), "1F334455#1122334455667788");
  // An 8-digit id below 0x800 is still extended (can-utils: the digit count decides).
  EXPECT_EQ(parse_ok("00000123#").can_id, 0x123u | CAN_EFF_FLAG);
  EXPECT_EQ(format(parse_ok("00000123#")), "00000123#");
}

TEST(FrameText, EmptyAndLowerCase) {
  const can::Frame f = parse_ok("7ff#");
  EXPECT_EQ(f.can_id, 0x7FFu);
  EXPECT_EQ(f.len, 0);
  EXPECT_EQ(parse_ok("123#deadbeef").data[0], 0xDE);
}

TEST(FrameText, Remote) {
  const can::Frame f = parse_ok("123#R");
  EXPECT_EQ(f.can_id, 0x123u | CAN_RTR_FLAG);
  EXPECT_EQ(f.len, 0);
  EXPECT_EQ(format(f), "123#R");
  const can::Frame g = parse_ok("123#R3");
  EXPECT_EQ(g.len, 3);
  EXPECT_EQ(format(g), "123#R3");
}

TEST(FrameText, CanFd) {
  const can::Frame f = parse_ok("1F334455##1DEADBEEF");
  EXPECT_TRUE(can::is_fd(f));
  EXPECT_EQ(f.flags & CANFD_BRS, CANFD_BRS);
  EXPECT_EQ(f.len, 4);
  EXPECT_EQ(format(f), "1F334455##1DEADBEEF");
  const can::Frame g = parse_ok("123##0");
  EXPECT_TRUE(can::is_fd(g));
  EXPECT_EQ(g.len, 0);
  EXPECT_EQ(format(g), "123##0");
  // 9 bytes is not an FD length: padded with zeros to 12, as cansend does.
  const can::Frame h = parse_ok("123##1.00.11.22.33.44.55.66.77.88");
  EXPECT_EQ(h.len, 12);
  EXPECT_EQ(h.data[8], 0x88);
  EXPECT_EQ(h.data[11], 0x00);
  // 64 bytes
  std::string big = "123##1" + std::string(128, 'A');
  EXPECT_EQ(parse_ok(big.c_str()).len, 64);
  EXPECT_EQ(format(parse_ok(big.c_str())), big);
}

TEST(FrameText, MalformedInputSaysWhy) {
  const std::pair<const char*, const char*> cases[] = {
      {"", "no '#'"},
      {"123", "no '#'"},
      {"12#00", "3 hex digits"},
      {"1234#00", "3 hex digits"},
      {"12G#00", "not a hex digit"},
      {"800#00", "above 7FF"},
      {"20000000#00", "above 1FFFFFFF"},
      {"123#0", "two hex digits"},
      {"123#DEADBEE", "two hex digits"},
      {"123#00112233445566778", "two hex digits"},
      {"123#001122334455667788", "more than 8"},
      {"123#XY", "not a hex digit"},
      {"123##", "FD flags"},
      {"123##G00", "FD flags"},
      {"123#R9", "0..8"},
      {"123#R12", "at most one"},
      {"123##8", "does not define"},
      {"123# 00", "not a hex digit"},
  };
  for (const auto& [text, says] : cases) {
    can::Frame f{};
    ErrorText e;
    EXPECT_EQ(parse_frame_text(text, f, &e), Status::kInvalidArgument) << text;
    EXPECT_NE(std::strstr(e.c_str(), says), nullptr) << text << " -> " << e.c_str();
  }
  std::string too_long = "123##1" + std::string(130, '0');
  can::Frame f{};
  EXPECT_EQ(parse_frame_text(too_long, f, nullptr), Status::kInvalidArgument);
}

TEST(FrameText, LogLineRoundTrip) {
  const can::Frame f = parse_ok("1F334455##1DEADBEEF");
  char line[256];
  format_log_line(1607954412123456ull, "vcan0", f, line, sizeof(line));
  EXPECT_STREQ(line, "(1607954412.123456) vcan0 1F334455##1DEADBEEF");
  TimeUs t = 0;
  char iface[32];
  can::Frame g{};
  ErrorText e;
  const std::string with_comment = std::string(line) + "  ; heartbeat from 3";
  ASSERT_EQ(parse_log_line(with_comment, t, iface, sizeof(iface), g, &e), Status::kOk) << e.c_str();
  EXPECT_EQ(t, 1607954412123456ull);
  EXPECT_STREQ(iface, "vcan0");
  EXPECT_EQ(std::memcmp(&f, &g, sizeof(f)), 0);
  // Small times pad like candump: ten digits of seconds.
  format_log_line(1500000, "bus0", parse_ok("123#"), line, sizeof(line));
  EXPECT_STREQ(line, "(0000000001.500000) bus0 123#");
}

TEST(FrameText, MalformedLogLines) {
  const char* cases[] = {"", "1.000000 vcan0 123#", "(1.5) vcan0 123#", "(1.000000)vcan0 123#",
                         "(1.000000) vcan0", "(1.00000x) vcan0 123#", "(1.000000) vcan0 12#"};
  for (const char* c : cases) {
    TimeUs t;
    char iface[16];
    can::Frame f;
    EXPECT_NE(parse_log_line(c, t, iface, sizeof(iface), f, nullptr), Status::kOk) << c;
  }
}

TEST(FrameText, ErrorFrameFormatsWithEightDigits) {
  can::Frame f{};
  f.can_id = CAN_ERR_FLAG | 0x4;
  f.len = 8;
  EXPECT_EQ(format(f), "20000004#0000000000000000");
}

// Hostile input: random strings over the syntax's alphabet never crash, and whatever parses formats
// back to text that parses to the same frame.
TEST(FrameText, RandomInputParsesOrFailsCleanly) {
  const char alphabet[] = "0123456789abcdefABCDEF#R.r xG\x01";
  uint64_t state = 12345;
  auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<uint32_t>(state >> 33);
  };
  size_t ok = 0;
  for (int i = 0; i < 50000; ++i) {
    std::string text;
    // Bias towards the shape ID#DATA so that some inputs are valid.
    const int id_len = (next() % 2) ? 3 : 8;
    for (int k = 0; k < id_len; ++k) text += "0123456789ABCDEF"[next() % 16];
    const uint32_t sep = next() % 10;
    text += sep < 5 ? "#" : sep < 9 ? "##" : "";
    const size_t n = next() % 40;
    for (size_t k = 0; k < n; ++k)
      text += (next() % 10 < 8) ? "0123456789abcdefABCDEF"[next() % 22] : alphabet[next() % (sizeof(alphabet) - 1)];
    can::Frame f{};
    if (parse_frame_text(text, f, nullptr) != Status::kOk) continue;
    ++ok;
    char buf[kFrameTextMax];
    format_frame_text(f, buf, sizeof(buf));
    can::Frame g{};
    ASSERT_EQ(parse_frame_text(buf, g, nullptr), Status::kOk) << text << " -> " << buf;
    EXPECT_EQ(std::memcmp(&f, &g, sizeof(f)), 0) << text << " -> " << buf;
  }
  EXPECT_GT(ok, 1000u);  // the generator does reach valid frames
}

TEST(FrameText, FormatTruncatesToTheBuffer) {
  const can::Frame f = parse_ok("1F334455##1DEADBEEF");
  char small[6];
  EXPECT_EQ(format_frame_text(f, small, sizeof(small)), std::strlen("1F334455##1DEADBEEF"));
  EXPECT_STREQ(small, "1F334");
}

}  // namespace
}  // namespace muitare::bus
