// A SocketCAN port whose interface is deleted and created again (a USB CAN adapter unplugged and
// plugged back) re-opens it by name by itself, counted; an interface only taken down and up keeps
// working. Needs a kernel with vcan and root for `ip link`: in the QEMU VM of tools/vcan-vm (this test
// is also built statically into BUILD/vm-tests), skipped elsewhere. Uses its own interface, vcanre.
#include <gtest/gtest.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "shared/bus/socketcan/socketcan_port.hpp"

namespace muitare::bus {
namespace {

constexpr const char* kIface = "vcanre";

bool sh(const char* cmd) { return std::system(cmd) == 0; }

bool make_iface() {
  return sh("ip link add dev vcanre type vcan 2>/dev/null") && sh("ip link set vcanre mtu 72 2>/dev/null || true") &&
         sh("ip link set vcanre up");
}

bool can_make_vcan() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return false;
  ::close(fd);
  if (if_nametoindex(kIface) != 0) sh("ip link del vcanre");
  return make_iface();
}

can::Frame frame(uint32_t id) {
  can::Frame f{};
  f.can_id = id | CAN_EFF_FLAG;
  f.len = 8;
  std::memset(f.data, 0xA5, 8);
  return f;
}

// Sends from `a` until `b` receives the id (both ports retry their re-open inside the calls).
bool gets_through(SocketCanPort& a, SocketCanPort& b, uint32_t id, int timeout_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end) {
    a.send(frame(id), 0);
    can::Frame f;
    for (int i = 0; i < 20; ++i) {
      if (b.receive(f, nullptr) == can::ReceiveResult::kFrame && (f.can_id & CAN_EFF_MASK) == id) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

class SocketCanReopen : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!can_make_vcan()) {
      const char* req = std::getenv("MUITARE_REQUIRE_VCAN");
      if (req != nullptr && std::strcmp(req, "1") == 0) FAIL() << "MUITARE_REQUIRE_VCAN=1 but cannot create vcanre";
      GTEST_SKIP() << "no kernel CAN or no permission to create vcan interfaces (runs in the VM: make vcan-vm)";
    }
  }
  void TearDown() override { sh("ip link del vcanre 2>/dev/null"); }
};

TEST_F(SocketCanReopen, InterfaceDeletedAndCreatedAgain) {
  ErrorText e;
  auto a = SocketCanPort::open(kIface, {}, &e);
  auto b = SocketCanPort::open(kIface, {}, &e);
  ASSERT_TRUE(a && b) << e.c_str();
  ASSERT_TRUE(gets_through(*a, *b, 0x100, 2000));
  ASSERT_TRUE(sh("ip link del vcanre"));
  can::Frame f;
  // The loss shows as errors, the port says so, and nothing blocks.
  bool lost = false;
  for (int i = 0; i < 100 && !lost; ++i) {
    a->send(frame(0x101), 0);
    b->receive(f, nullptr);
    lost = a->interface_lost() && b->interface_lost();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_TRUE(lost) << "a: errno " << a->last_errno() << ", b: errno " << b->last_errno();
  EXPECT_EQ(a->poll_fd(), -1);
  ASSERT_TRUE(make_iface());
  EXPECT_TRUE(gets_through(*a, *b, 0x102, 3000));
  EXPECT_FALSE(a->interface_lost());
  EXPECT_EQ(a->losses(), 1u);
  EXPECT_EQ(a->reopens(), 1u);
  EXPECT_EQ(b->reopens(), 1u);
}

TEST_F(SocketCanReopen, InterfaceDownAndUpKeepsTheSocket) {
  ErrorText e;
  auto a = SocketCanPort::open(kIface, {}, &e);
  auto b = SocketCanPort::open(kIface, {}, &e);
  ASSERT_TRUE(a && b) << e.c_str();
  ASSERT_TRUE(gets_through(*a, *b, 0x200, 2000));
  ASSERT_TRUE(sh("ip link set vcanre down"));
  can::Frame f;
  for (int i = 0; i < 10; ++i) {
    a->send(frame(0x201), 0);
    b->receive(f, nullptr);
  }
  ASSERT_TRUE(sh("ip link set vcanre up"));
  EXPECT_TRUE(gets_through(*a, *b, 0x202, 2000));
  EXPECT_EQ(a->reopens(), 0u);
  EXPECT_EQ(b->reopens(), 0u);
}

}  // namespace
}  // namespace muitare::bus
