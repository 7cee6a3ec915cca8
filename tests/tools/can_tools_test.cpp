// muitare-canbus, muitare-candump, muitare-cansend and tools/vcan-up as a user runs them, on the
// userspace bus (the host kernel has no CAN). The candump log is checked by can-utils' log2asc.
#include <gtest/gtest.h>
#include <fcntl.h>

#include <cctype>
#include <sstream>
#include <string>

#include "shared/bus/text/frame_text.hpp"
#include "tests/tools/process.hpp"
#if MUITARE_TEST_DESCRIBE
#include "shared/protocol/messages.hpp"
#endif

namespace muitare::testing {
namespace {

std::string bus_name(const char* what) { return "tt" + std::to_string(::getpid()) + what; }

// "(ssssssssss.uuuuuu) IFACE ID#..." with a 3- or 8-digit upper-case hex id (no std::regex: GCC 12
// warns inside it under the sanitizers).
bool is_log_line(const std::string& line, const std::string& iface) {
  if (line.size() < 21 || line[0] != '(' || line[11] != '.' || line[18] != ')' || line[19] != ' ') return false;
  for (int i = 1; i < 18; ++i)
    if (i != 11 && !std::isdigit(static_cast<unsigned char>(line[i]))) return false;
  const std::string rest = line.substr(20);
  if (rest.compare(0, iface.size() + 1, iface + " ") != 0) return false;
  const std::string frame = rest.substr(iface.size() + 1);
  const size_t hash = frame.find('#');
  if (hash != 3 && hash != 8) return false;
  for (size_t i = 0; i < hash; ++i)
    if (!std::isxdigit(static_cast<unsigned char>(frame[i])) || std::islower(static_cast<unsigned char>(frame[i])))
      return false;
  return true;
}

bool have_log2asc() { return ::access("/usr/bin/log2asc", X_OK) == 0; }

TEST(Canbus, StartsAndStopsCleanlyOnSigterm) {
  const std::string name = bus_name("term");
  Child bus({tool("muitare-canbus"), name}, "bus-term");
  ASSERT_TRUE(bus.started());
  ASSERT_TRUE(wait_bus_sockets(name, 1)) << bus.err();
  bus.signal(SIGTERM);
  EXPECT_EQ(bus.wait(5000), 0) << bus.err();
  EXPECT_NE(bus.err().find("stopped"), std::string::npos) << bus.err();
  EXPECT_EQ(bus_socket_count(name), 0);
}

TEST(Canbus, SigintToo) {
  const std::string name = bus_name("int");
  Child bus({tool("muitare-canbus"), name}, "bus-int");
  ASSERT_TRUE(wait_bus_sockets(name, 1)) << bus.err();
  bus.signal(SIGINT);
  EXPECT_EQ(bus.wait(5000), 0) << bus.err();
}

TEST(Canbus, RefusesABadNameOrATakenOne) {
  std::string err;
  EXPECT_EQ(run({tool("muitare-canbus"), "bad/name"}, "bus-bad", nullptr, &err), 1);
  EXPECT_NE(err.find("0x2f"), std::string::npos) << err;
  const std::string name = bus_name("taken");
  Child bus({tool("muitare-canbus"), name}, "bus-taken");
  ASSERT_TRUE(wait_bus_sockets(name, 1));
  EXPECT_EQ(run({tool("muitare-canbus"), name}, "bus-taken2", nullptr, &err), 2);
  EXPECT_NE(err.find("already running"), std::string::npos) << err;
}

TEST(CanTools, CansendToCandumpAndTheLogReadsInLog2asc) {
  const std::string name = bus_name("dump");
  Child bus({tool("muitare-canbus"), name}, "bus-dump");
  ASSERT_TRUE(wait_bus_sockets(name, 1)) << bus.err();
  Child dump({tool("muitare-candump"), "bus:" + name, "-n", "4", "-T", "10000"}, "dump");
  ASSERT_TRUE(wait_bus_sockets(name, 2)) << dump.err();  // candump is connected and accepted
  std::string err;
  ASSERT_EQ(run({tool("muitare-cansend"), "bus:" + name, "123#DEADBEEF", "1F334455##1DEADBEEF", "00000123#R",
                 "0C000100#0102030405060708"},
                "send", nullptr, &err),
            0)
      << err;
  ASSERT_EQ(dump.wait(10000), 0) << dump.err();
  const std::string log = dump.out();
  std::istringstream lines(log);
  std::string line;
  std::vector<std::string> frames;
  while (std::getline(lines, line)) {
    EXPECT_TRUE(is_log_line(line, name)) << line;
    std::istringstream words(line);
    std::string t, iface, frame;
    words >> t >> iface >> frame;
    frames.push_back(frame);
  }
  EXPECT_EQ(frames, (std::vector<std::string>{"123#DEADBEEF", "1F334455##1DEADBEEF", "00000123#R",
                                               "0C000100#0102030405060708"}));
  if (!have_log2asc()) GTEST_SKIP() << "can-utils' log2asc is not installed (apt-get install can-utils)";
  std::string asc;
  ASSERT_EQ(run({"/usr/bin/log2asc", "-I", dump.out_path(), name}, "log2asc", &asc, &err), 0) << err;
  EXPECT_NE(asc.find("base hex  timestamps absolute"), std::string::npos) << asc;
  EXPECT_NE(asc.find("1  123             Rx   d 4 DE AD BE EF"), std::string::npos) << asc;
  EXPECT_NE(asc.find("CANFD   1 Rx   1F334455x"), std::string::npos) << asc;
  EXPECT_NE(asc.find("1 0 4  4 DE AD BE EF"), std::string::npos) << asc;
  EXPECT_NE(asc.find("1  123x            Rx   r"), std::string::npos) << asc;
  EXPECT_NE(asc.find("1  C000100x        Rx   d 8 01 02 03 04 05 06 07 08"), std::string::npos) << asc;
}

#if MUITARE_TEST_DESCRIBE
TEST(CanTools, CandumpDecodesCatalogFrames) {
  const std::string name = bus_name("decode");
  Child bus({tool("muitare-canbus"), name}, "bus-decode");
  ASSERT_TRUE(wait_bus_sockets(name, 1));
  Child dump({tool("muitare-candump"), "bus:" + name, "-n", "1", "-T", "10000"}, "dump-decode");
  ASSERT_TRUE(wait_bus_sockets(name, 2));
  protocol::Heartbeat hb;
  hb.counter = 3;
  hb.session = 4660;
  const can::Frame f = protocol::encode(hb, 1, protocol::kServerNode);
  char text[bus::kFrameTextMax];
  bus::format_frame_text(f, text, sizeof(text));
  std::string err;
  ASSERT_EQ(run({tool("muitare-cansend"), "bus:" + name, text}, "send-decode", nullptr, &err), 0) << err;
  ASSERT_EQ(dump.wait(10000), 0) << dump.err();
  const std::string out = dump.out();
  EXPECT_NE(out.find(text), std::string::npos) << out;
  EXPECT_NE(out.find("  ; Heartbeat 1->0"), std::string::npos) << out;
  EXPECT_NE(out.find("session=4660"), std::string::npos) << out;
}
#endif

TEST(CanTools, CandumpStopsAfterIdleTimeout) {
  const std::string name = bus_name("idle");
  Child bus({tool("muitare-canbus"), name}, "bus-idle");
  ASSERT_TRUE(wait_bus_sockets(name, 1));
  const auto t0 = std::chrono::steady_clock::now();
  std::string out, err;
  EXPECT_EQ(run({tool("muitare-candump"), "bus:" + name, "-T", "300"}, "dump-idle", &out, &err, 5000), 0) << err;
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(ms, 300);
  EXPECT_LT(ms, 3000);
  EXPECT_EQ(out, "");
}

TEST(CanTools, CandumpEndsWhenTheBusGoesAway) {
  const std::string name = bus_name("gone");
  auto bus = std::make_unique<Child>(std::vector<std::string>{tool("muitare-canbus"), name}, "bus-gone");
  ASSERT_TRUE(wait_bus_sockets(name, 1));
  Child dump({tool("muitare-candump"), "bus:" + name}, "dump-gone");
  ASSERT_TRUE(wait_bus_sockets(name, 2));
  // The socket shows at connect(); give candump time to greet the bus and reach its read loop.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  bus->signal(SIGTERM);
  EXPECT_EQ(bus->wait(5000), 0);
  EXPECT_EQ(dump.wait(5000), 3);
  EXPECT_NE(dump.err().find("went away"), std::string::npos) << dump.err();
}

TEST(CanTools, CansendValidatesBeforeSendingAnything) {
  const std::string name = bus_name("bad");
  Child bus({tool("muitare-canbus"), name}, "bus-bad2");
  ASSERT_TRUE(wait_bus_sockets(name, 1));
  Child dump({tool("muitare-candump"), "bus:" + name, "-T", "500"}, "dump-bad");
  ASSERT_TRUE(wait_bus_sockets(name, 2));
  std::string err;
  EXPECT_EQ(run({tool("muitare-cansend"), "bus:" + name, "123#00", "123#0"}, "send-bad", nullptr, &err), 1);
  EXPECT_NE(err.find("two hex digits"), std::string::npos) << err;
  EXPECT_EQ(run({tool("muitare-cansend"), "bus:" + name, "800#00"}, "send-bad2", nullptr, &err), 1);
  EXPECT_NE(err.find("above 7FF"), std::string::npos) << err;
  EXPECT_EQ(run({tool("muitare-cansend"), "bus:" + name, "123##1" + std::string(130, 'A')}, "send-bad3", nullptr, &err), 1);
  EXPECT_NE(err.find("more than 64"), std::string::npos) << err;
  EXPECT_EQ(run({tool("muitare-cansend"), "bus:" + name}, "send-usage", nullptr, &err), 1);
  EXPECT_NE(err.find("usage"), std::string::npos) << err;
  EXPECT_EQ(dump.wait(5000), 0);
  EXPECT_EQ(dump.out(), "");  // nothing of the bad batch went out
}

TEST(CanTools, ClearErrorsForBadAddresses) {
  std::string err;
  EXPECT_EQ(run({tool("muitare-cansend"), "bus:" + bus_name("none"), "123#00"}, "send-none", nullptr, &err), 2);
  EXPECT_NE(err.find("no userspace bus"), std::string::npos) << err;
  EXPECT_EQ(run({tool("muitare-candump"), "mem:"}, "dump-mem", nullptr, &err), 2);
  EXPECT_NE(err.find("in-process"), std::string::npos) << err;
  EXPECT_EQ(run({tool("muitare-candump"), "vcan0"}, "dump-noscheme", nullptr, &err), 1);
  EXPECT_NE(err.find("no known scheme"), std::string::npos) << err;
  EXPECT_EQ(run({tool("muitare-candump"), "bus:x", "-n", "zero"}, "dump-n", nullptr, &err), 1);
  if (::access("/proc/net/can", F_OK) != 0) {  // no CAN in this kernel
    EXPECT_EQ(run({tool("muitare-cansend"), "socketcan:vcan0", "123#00"}, "send-nocan", nullptr, &err), 2);
    EXPECT_NE(err.find("no CAN support"), std::string::npos) << err;
  }
}

TEST(VcanUp, FallsBackToTheUserspaceBusAndSaysSo) {
  const std::string name = bus_name("up");
  std::string out, err;
  const std::string script = source_dir() + "/tools/vcan-up";
  ASSERT_EQ(run({"/bin/bash", script, name, "--build", build_dir()}, "vcan-up", &out, &err), 0) << out << err;
  const size_t last_nl = out.find_last_of('\n', out.size() - 2);
  const std::string last = out.substr(last_nl == std::string::npos ? 0 : last_nl + 1);
  if (last.rfind("socketcan:", 0) == 0) {  // a kernel with vcan, and we are root: clean up
    run({"/sbin/ip", "link", "del", name}, "ip-del");
    GTEST_SKIP() << "this kernel has vcan; the fallback cannot be seen here";
  }
  EXPECT_EQ(last, "bus:" + name + "\n");
  EXPECT_NE(out.find("started the userspace bus"), std::string::npos) << out;
  const size_t at = out.find("(pid ");
  ASSERT_NE(at, std::string::npos) << out;
  const pid_t pid = static_cast<pid_t>(std::atoi(out.c_str() + at + 5));
  ASSERT_GT(pid, 1) << out;
  EXPECT_EQ(bus_socket_count(name), 1);
  // Running it again reuses the bus.
  ASSERT_EQ(run({"/bin/bash", script, name, "--build", build_dir()}, "vcan-up2", &out, &err), 0);
  EXPECT_NE(out.find("already running"), std::string::npos) << out;
  ::kill(pid, SIGTERM);
  for (int i = 0; i < 400 && bus_socket_count(name) > 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_EQ(bus_socket_count(name), 0);
}

}  // namespace
}  // namespace muitare::testing
