// SocketCAN port. On a kernel without CAN (this project's machines) only the clear failure is
// tested; with a CAN interface (the QEMU VM of tools/vcan-vm, or a host with vcan) the real path is.
// The interface comes from MUITARE_VCAN (default vcan0); MUITARE_REQUIRE_VCAN=1 turns a missing
// interface into a failure instead of a skip (the VM sets it, so a broken VM cannot pass silently).
#include "shared/bus/socketcan/socketcan_port.hpp"

#include <gtest/gtest.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <string>

namespace muitare::bus {
namespace {

const char* iface() {
  const char* v = std::getenv("MUITARE_VCAN");
  return v != nullptr && v[0] != '\0' ? v : "vcan0";
}
bool vcan_required() {
  const char* v = std::getenv("MUITARE_REQUIRE_VCAN");
  return v != nullptr && std::strcmp(v, "1") == 0;
}
bool kernel_has_can() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return false;
  ::close(fd);
  return true;
}
bool vcan_available() { return kernel_has_can() && if_nametoindex(iface()) != 0; }

#define REQUIRE_VCAN()                                                                                    \
  do {                                                                                                    \
    if (!vcan_available()) {                                                                              \
      if (vcan_required()) FAIL() << "MUITARE_REQUIRE_VCAN=1 but " << iface() << " is not usable";       \
      GTEST_SKIP() << "no SocketCAN interface " << iface()                                               \
                   << " on this kernel (the test runs in the VM: make vcan-vm, ctest -R vcan_vm)";        \
    }                                                                                                     \
  } while (0)

can::Frame fd_frame(uint32_t id, uint8_t len, uint8_t fill) {
  can::Frame f{};
  f.can_id = id | CAN_EFF_FLAG;
  f.len = len;
  f.flags = CANFD_FDF | CANFD_BRS;
  std::memset(f.data, fill, len);
  return f;
}

bool receive_wait(SocketCanPort& p, can::Frame& f, int timeout_ms = 1000) {
  for (int i = 0; i < 2; ++i) {
    if (p.receive(f, nullptr) == can::ReceiveResult::kFrame) return true;
    p.wait_readable(timeout_ms);
  }
  return p.receive(f, nullptr) == can::ReceiveResult::kFrame;
}

TEST(SocketCan, OpenFailsClearlyWithoutCan) {
  if (kernel_has_can()) GTEST_SKIP() << "this kernel has CAN; the no-CAN message cannot be seen here";
  ErrorText e;
  EXPECT_EQ(SocketCanPort::open("vcan0", {}, &e), nullptr);
  EXPECT_NE(std::strstr(e.c_str(), "no CAN support"), nullptr) << e.c_str();
  EXPECT_NE(std::strstr(e.c_str(), "bus:NAME"), nullptr) << e.c_str();
}

TEST(SocketCan, MissingInterfaceIsNamed) {
  if (!kernel_has_can()) GTEST_SKIP() << "no CAN in this kernel";
  ErrorText e;
  EXPECT_EQ(SocketCanPort::open("nosuchcan9", {}, &e), nullptr);
  EXPECT_NE(std::strstr(e.c_str(), "no such interface"), nullptr) << e.c_str();
}

TEST(SocketCan, BadNameIsRefused) {
  ErrorText e;
  EXPECT_EQ(SocketCanPort::open("", {}, &e), nullptr);
  EXPECT_EQ(SocketCanPort::open("a-very-long-interface-name", {}, &e), nullptr);
}

TEST(SocketCan, FdAndClassicFramesBetweenTwoSockets) {
  REQUIRE_VCAN();
  ErrorText e;
  auto a = SocketCanPort::open(iface(), {}, &e);
  ASSERT_NE(a, nullptr) << e.c_str();
  auto b = SocketCanPort::open(iface(), {}, &e);
  ASSERT_NE(b, nullptr) << e.c_str();
  EXPECT_TRUE(a->interface_is_fd());
  const can::Frame f = fd_frame(0x1ABCDE, 64, 0x5A);
  ASSERT_EQ(a->send(f, monotonic_now_us() + 100000), can::SendResult::kSent);
  can::Frame g{};
  ASSERT_TRUE(receive_wait(*b, g));
  EXPECT_EQ(g.can_id, f.can_id);
  EXPECT_EQ(g.len, 64);
  EXPECT_TRUE(can::is_fd(g) || (g.flags & CANFD_BRS) != 0);  // kernels before 6.2 do not set FDF on rx
  EXPECT_EQ(std::memcmp(g.data, f.data, 64), 0);
  can::Frame c{};
  c.can_id = 0x123;
  c.len = 3;
  c.data[0] = 1;
  c.data[1] = 2;
  c.data[2] = 3;
  ASSERT_EQ(a->send(c, monotonic_now_us() + 100000), can::SendResult::kSent);
  ASSERT_TRUE(receive_wait(*b, g));
  EXPECT_EQ(g.can_id, 0x123u);
  EXPECT_EQ(g.len, 3);
  EXPECT_FALSE(can::is_fd(g));
  EXPECT_EQ(g.data[2], 3);
  EXPECT_EQ(a->receive(g, nullptr), can::ReceiveResult::kEmpty);  // no own echo by default
  EXPECT_EQ(a->counters().tx_frames, 2u);
  EXPECT_EQ(b->counters().rx_frames, 2u);
}

TEST(SocketCan, OwnMessagesWhenAsked) {
  REQUIRE_VCAN();
  PortOptions echo;
  echo.receive_own = true;
  ErrorText e;
  auto a = SocketCanPort::open(iface(), echo, &e);
  ASSERT_NE(a, nullptr) << e.c_str();
  ASSERT_EQ(a->send(fd_frame(0x77, 8, 1), monotonic_now_us() + 100000), can::SendResult::kSent);
  can::Frame g{};
  ASSERT_TRUE(receive_wait(*a, g));
  EXPECT_EQ(can::raw_id(g), 0x77u);
}

TEST(SocketCan, KernelFilters) {
  REQUIRE_VCAN();
  PortOptions o;
  o.add_filter(0x100 | CAN_EFF_FLAG, 0x1FFFFF00u | CAN_EFF_FLAG);
  ErrorText e;
  auto a = SocketCanPort::open(iface(), {}, &e);
  auto b = SocketCanPort::open(iface(), o, &e);
  ASSERT_NE(b, nullptr) << e.c_str();
  a->send(fd_frame(0x201, 8, 0), monotonic_now_us() + 100000);
  a->send(fd_frame(0x1AB, 8, 0), monotonic_now_us() + 100000);
  can::Frame g{};
  ASSERT_TRUE(receive_wait(*b, g));
  EXPECT_EQ(can::raw_id(g), 0x1ABu);
  EXPECT_EQ(b->receive(g, nullptr), can::ReceiveResult::kEmpty);
  // Changed at run time: now everything passes.
  ASSERT_EQ(b->set_filters(nullptr, 0, &e), Status::kOk) << e.c_str();
  a->send(fd_frame(0x201, 8, 0), monotonic_now_us() + 100000);
  ASSERT_TRUE(receive_wait(*b, g));
  EXPECT_EQ(can::raw_id(g), 0x201u);
}

TEST(SocketCan, InvalidFramesAreErrorsNotSent) {
  REQUIRE_VCAN();
  ErrorText e;
  auto a = SocketCanPort::open(iface(), {}, &e);
  ASSERT_NE(a, nullptr);
  can::Frame bad = fd_frame(1, 9, 0);
  EXPECT_EQ(a->send(bad, 0), can::SendResult::kError);
  EXPECT_EQ(a->counters().errors, 1u);
}

TEST(SocketCan, ManyFramesInOrder) {
  REQUIRE_VCAN();
  ErrorText e;
  auto a = SocketCanPort::open(iface(), {}, &e);
  auto b = SocketCanPort::open(iface(), {}, &e);
  ASSERT_NE(b, nullptr);
  constexpr uint32_t kFrames = 5000;
  // At most this many frames in flight: a socket's receive buffer is finite, and on a slow (emulated)
  // machine the kernel may deliver a whole burst before the reader runs; beyond the buffer vcan drops,
  // as a real bus's receiver would. In-order, lossless delivery is what is tested, within that window.
  constexpr uint32_t kWindow = 64;
  uint32_t next = 0;
  for (uint32_t i = 0; i < kFrames; ++i) {
    while (i - next >= kWindow) {
      can::Frame g;
      ASSERT_TRUE(receive_wait(*b, g, 1000)) << "frame " << next << " never arrived";
      uint32_t seq;
      std::memcpy(&seq, g.data, 4);
      ASSERT_EQ(seq, next);
      ++next;
    }
    can::Frame f = fd_frame(0x42, 8, 0);
    std::memcpy(f.data, &i, 4);
    ASSERT_EQ(a->send(f, monotonic_now_us() + 1000000), can::SendResult::kSent);
    can::Frame g;
    while (b->receive(g, nullptr) == can::ReceiveResult::kFrame) {
      uint32_t seq;
      std::memcpy(&seq, g.data, 4);
      ASSERT_EQ(seq, next);
      ++next;
    }
  }
  can::Frame g;
  while (next < kFrames && receive_wait(*b, g, 200)) {
    uint32_t seq;
    std::memcpy(&seq, g.data, 4);
    ASSERT_EQ(seq, next);
    ++next;
  }
  EXPECT_EQ(next, kFrames);
  EXPECT_EQ(b->counters().rx_overflows, 0u);
}

}  // namespace
}  // namespace muitare::bus
