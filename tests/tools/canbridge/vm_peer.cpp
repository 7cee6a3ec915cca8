// canbridge-vm-peer BUS N: the host side of the bridge check into the vcan VM. Waits (sync frames)
// until the echo in the VM answers through both bridges, sends N numbered frames (classic and CAN FD
// alternating, at most 64 in flight) and checks every echo arrives in order and intact, then times
// 200 single round trips, and sends the done marker (not with --keep: the echo then keeps running,
// e.g. while agents in the VM work; tools/vcan-vm/hil). Exit 0 when all came back.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "shared/bus/open_port.hpp"
#include "tests/tools/canbridge/numbered_frames.hpp"

namespace {
using namespace muitare;

bool next_echo(bus::PollablePort& port, can::Frame& f, TimeUs until) {
  for (;;) {
    if (port.receive(f, nullptr) == can::ReceiveResult::kFrame) {
      if ((f.can_id & 0x1FFFFF00u) == 0x200) return true;
      continue;
    }
    const TimeUs now = bus::monotonic_now_us();
    if (now >= until) return false;
    port.wait_readable(static_cast<int>(std::min<TimeUs>((until - now) / 1000 + 1, 100)));
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: canbridge-vm-peer BUS N [--wait-s S] [--keep]\n");
    return 2;
  }
  const uint32_t n = static_cast<uint32_t>(std::atoi(argv[2]));
  int wait_s = 180;
  bool keep = false;
  for (int i = 3; i < argc; ++i) {
    if (std::strcmp(argv[i], "--wait-s") == 0 && i + 1 < argc) wait_s = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--keep") == 0) keep = true;
  }
  bus::ErrorText e;
  bus::PortOptions o;
  o.add_filter(0x200 | CAN_EFF_FLAG, 0x1FFFFF00u | CAN_EFF_FLAG);
  auto port = bus::open_os_port(argv[1], o, &e);
  if (port == nullptr) {
    std::fprintf(stderr, "canbridge-vm-peer: %s\n", e.c_str());
    return 2;
  }
  // 1. Sync: the VM boots, its bridge and echo start; ask until the first answer.
  const TimeUs t_sync = bus::monotonic_now_us();
  can::Frame f{};
  bool synced = false;
  while (!synced && bus::monotonic_now_us() < t_sync + static_cast<TimeUs>(wait_s) * 1000000) {
    port->send(testing::numbered(0x100, testing::kSyncMarker), bus::monotonic_now_us() + 100000);
    const TimeUs until = bus::monotonic_now_us() + 200000;
    while (next_echo(*port, f, until))
      if (testing::sequence_of(f) == testing::kSyncMarker) synced = true;
  }
  if (!synced) {
    std::fprintf(stderr, "canbridge-vm-peer: no answer from the VM within %d s\n", wait_s);
    return 1;
  }
  std::fprintf(stderr, "canbridge-vm-peer: the VM answers (%.1f s after start)\n",
               static_cast<double>(bus::monotonic_now_us() - t_sync) / 1e6);
  // Late sync echoes may still come: drain them for a moment.
  while (next_echo(*port, f, bus::monotonic_now_us() + 300000)) {
  }
  // 2. N frames, windowed, checked in order.
  const TimeUs t0 = bus::monotonic_now_us();
  uint32_t sent = 0, got = 0, bad = 0;
  constexpr uint32_t kWindow = 64;
  const TimeUs give_up = t0 + 120'000'000;
  while (got < n && bus::monotonic_now_us() < give_up) {
    while (sent < n && sent - got < kWindow) {
      if (port->send(testing::numbered(0x100, sent), bus::monotonic_now_us() + 100000) == can::SendResult::kSent) ++sent;
      else break;
    }
    if (!next_echo(*port, f, bus::monotonic_now_us() + 5'000'000)) break;
    const uint32_t seq = testing::sequence_of(f);
    if (seq == testing::kSyncMarker) continue;
    can::Frame want = testing::numbered(0x200, seq);
    if (seq != got || std::memcmp(&f, &want, sizeof(f)) != 0) ++bad;
    got = seq + 1;
  }
  const double secs = static_cast<double>(bus::monotonic_now_us() - t0) / 1e6;
  // 3. Round trips, one frame at a time.
  std::vector<double> rtt;
  for (uint32_t i = 0; i < 200; ++i) {
    const uint32_t seq = n + i;
    const TimeUs s = bus::monotonic_now_us();
    port->send(testing::numbered(0x100, seq), s + 100000);
    while (next_echo(*port, f, s + 2'000'000)) {
      if (testing::sequence_of(f) == seq) {
        rtt.push_back(static_cast<double>(bus::monotonic_now_us() - s));
        break;
      }
    }
  }
  std::sort(rtt.begin(), rtt.end());
  if (!keep) port->send(testing::numbered(0x100, testing::kDoneMarker), bus::monotonic_now_us() + 100000);
  const bool ok = got == n && bad == 0 && rtt.size() == 200;
  std::printf("canbridge-vm-peer: %u of %u frames back in order (%u wrong), %.0f frames/s each way; "
              "round trip p50 %.0f us, p99 %.0f us (%zu of 200)\n",
              got, n, bad, got / secs, rtt.empty() ? -1.0 : rtt[rtt.size() / 2],
              rtt.empty() ? -1.0 : rtt[std::min(rtt.size() - 1, rtt.size() * 99 / 100)], rtt.size());
  return ok ? 0 : 1;
}
