// Our ISO-TP (shared/protocol/isotp.hpp, over a SocketCanPort) against the Linux kernel's own
// ISO 15765-2 implementation (CAN_ISOTP sockets), both directions, classic CAN and CAN FD, single
// frames, segmented messages, block size and the 32-bit first-frame length escape (> 4095 bytes).
// Needs a kernel with CAN (the vcan VM: tools/vcan-vm/run); skips elsewhere unless MUITARE_REQUIRE_VCAN=1.
#include <gtest/gtest.h>
#include <linux/can/isotp.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <thread>
#include <vector>

#include "shared/bus/socketcan/socketcan_port.hpp"
#include "shared/protocol/ids.hpp"
#include "shared/protocol/isotp.hpp"

namespace muitare::bus {
namespace {

using protocol::NodeId;
namespace isotp = protocol::isotp;

constexpr NodeId kKernelNode = 0;  // the kernel socket plays the server
constexpr NodeId kOurNode = 1;

const char* iface() {
  const char* v = std::getenv("MUITARE_VCAN");
  return v != nullptr && v[0] != '\0' ? v : "vcan0";
}

bool isotp_available() {
  const int fd = ::socket(PF_CAN, SOCK_DGRAM, CAN_ISOTP);
  if (fd < 0) return false;
  ::close(fd);
  return if_nametoindex(iface()) != 0;
}

struct Mode {
  const char* name;
  bool fd;
};

// A kernel ISO-TP socket at node 0 talking to node 1 with normal fixed addressing.
int open_kernel_socket(bool fd, uint8_t bs) {
  const int s = ::socket(PF_CAN, SOCK_DGRAM, CAN_ISOTP);
  if (s < 0) return -1;
  can_isotp_options opts{};
  opts.flags = CAN_ISOTP_TX_PADDING;
  opts.txpad_content = 0xCC;
  setsockopt(s, SOL_CAN_ISOTP, CAN_ISOTP_OPTS, &opts, sizeof(opts));
  can_isotp_fc_options fc{};
  fc.bs = bs;
  fc.stmin = 0;
  setsockopt(s, SOL_CAN_ISOTP, CAN_ISOTP_RECV_FC, &fc, sizeof(fc));
  if (fd) {
    can_isotp_ll_options ll{};
    ll.mtu = CANFD_MTU;
    ll.tx_dl = 64;
    ll.tx_flags = CANFD_BRS;
    if (setsockopt(s, SOL_CAN_ISOTP, CAN_ISOTP_LL_OPTS, &ll, sizeof(ll)) != 0) {
      ::close(s);
      return -1;
    }
  }
  timeval tv{10, 0};
  setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  setsockopt(s, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof(tv));
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(if_nametoindex(iface()));
  addr.can_addr.tp.tx_id = protocol::isotp_id(kOurNode, kKernelNode) | CAN_EFF_FLAG;
  addr.can_addr.tp.rx_id = protocol::isotp_id(kKernelNode, kOurNode) | CAN_EFF_FLAG;
  if (::bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    ::close(s);
    return -1;
  }
  return s;
}

std::vector<uint8_t> pattern(size_t n, uint8_t seed) {
  std::vector<uint8_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<uint8_t>(seed + i * 7 + (i >> 8));
  return v;
}

using OurEndpoint = isotp::Endpoint<1, 9000>;

// Runs our endpoint (frames in, step) until `done` or the timeout.
template <typename Done>
bool pump(OurEndpoint& ep, SocketCanPort& port, Done done, int timeout_ms) {
  const TimeUs end = monotonic_now_us() + static_cast<TimeUs>(timeout_ms) * 1000;
  while (!done()) {
    TimeUs now = monotonic_now_us();
    if (now > end) return false;
    can::Frame f;
    while (port.receive(f, nullptr) == can::ReceiveResult::kFrame) ep.on_frame(f, monotonic_now_us());
    now = monotonic_now_us();
    ep.step(now, port);
    const TimeUs wake = ep.next_wakeup();
    if (wake > now) {
      const TimeUs wait_us = wake - now;
      port.wait_readable(wait_us > 2000 ? 2 : 0);
    }
  }
  return true;
}

class IsoTpKernelInterop : public ::testing::TestWithParam<Mode> {
 protected:
  void SetUp() override {
    if (!isotp_available()) {
      const char* req = std::getenv("MUITARE_REQUIRE_VCAN");
      if (req != nullptr && std::strcmp(req, "1") == 0) FAIL() << "no CAN_ISOTP socket or no " << iface();
      GTEST_SKIP() << "no kernel CAN_ISOTP or no " << iface() << " (runs in the VM: tools/vcan-vm/run)";
    }
    cfg_.tx_dl = GetParam().fd ? 64 : 8;
    cfg_.brs = GetParam().fd;
    cfg_.block_size = 5;  // our receiver asks the kernel sender to wait for a flow control every 5 frames
    // Under emulation on a loaded host the VM can stall for a while: our timers get room (the kernel's
    // own 1 s timers cannot be changed from userspace).
    cfg_.n_as_us = 5000000;
    cfg_.n_bs_us = 5000000;
    cfg_.n_cr_us = 5000000;
  }
  isotp::Config cfg_;
};

const size_t kSizes[] = {1, 7, 62, 63, 100, 1000, 4095, 4096, 8200};

TEST_P(IsoTpKernelInterop, OursToKernel) {
  ErrorText e;
  auto port = SocketCanPort::open(iface(), {}, &e);
  ASSERT_NE(port, nullptr) << e.c_str();
  const int ks = open_kernel_socket(GetParam().fd, 4);
  ASSERT_GE(ks, 0) << strerror(errno);
  auto owned = std::make_unique<OurEndpoint>(kOurNode, cfg_);
  OurEndpoint& ep = *owned;
  for (size_t size : kSizes) {
    const std::vector<uint8_t> msg = pattern(size, static_cast<uint8_t>(size));
    std::vector<uint8_t> got(10000);
    std::atomic<ssize_t> n{-2};
    std::thread reader([&] { n = ::read(ks, got.data(), got.size()); });
    ASSERT_EQ(ep.send(kKernelNode, msg.data(), msg.size(), monotonic_now_us()), Status::kOk) << size;
    bool ended = false;
    isotp::Event ev;
    EXPECT_TRUE(pump(ep, *port, [&] {
      while (ep.poll_event(ev))
        if (ev.direction == isotp::Direction::kTx) ended = true;
      return ended;
    }, 10000)) << "size " << size;
    reader.join();
    EXPECT_EQ(ev.result, isotp::NResult::kOk) << "size " << size << ": " << isotp::to_string(ev.result);
    ASSERT_EQ(n.load(), static_cast<ssize_t>(size)) << "size " << size << " errno " << strerror(errno);
    got.resize(size);
    EXPECT_EQ(got, msg) << "size " << size;
  }
  ::close(ks);
}

TEST_P(IsoTpKernelInterop, KernelToOurs) {
  ErrorText e;
  auto port = SocketCanPort::open(iface(), {}, &e);
  ASSERT_NE(port, nullptr) << e.c_str();
  const int ks = open_kernel_socket(GetParam().fd, 0);
  ASSERT_GE(ks, 0) << strerror(errno);
  auto owned = std::make_unique<OurEndpoint>(kOurNode, cfg_);
  OurEndpoint& ep = *owned;
  for (size_t size : kSizes) {
    const std::vector<uint8_t> msg = pattern(size, static_cast<uint8_t>(size + 1));
    std::atomic<ssize_t> n{-2};
    std::thread writer([&] { n = ::write(ks, msg.data(), msg.size()); });
    isotp::RxMessage rx;
    std::vector<uint8_t> got;
    EXPECT_TRUE(pump(ep, *port, [&] {
      if (!ep.next_message(rx)) return false;
      got.assign(rx.data, rx.data + rx.size);
      ep.release(rx.peer);
      return true;
    }, 10000)) << "size " << size;
    writer.join();
    EXPECT_EQ(n.load(), static_cast<ssize_t>(size)) << "size " << size;
    EXPECT_EQ(rx.peer, kKernelNode);
    EXPECT_EQ(got, msg) << "size " << size;
  }
  ::close(ks);
}

INSTANTIATE_TEST_SUITE_P(Modes, IsoTpKernelInterop,
                         ::testing::Values(Mode{"classic", false}, Mode{"fd", true}),
                         [](const ::testing::TestParamInfo<Mode>& i) { return std::string(i.param.name); });

}  // namespace
}  // namespace muitare::bus
