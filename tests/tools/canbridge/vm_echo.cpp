// canbridge-vm-echo IF [--idle-s S]: runs inside the vcan VM on a real SocketCAN interface. Every
// frame of the 0x100 identifier block (the host's numbered frames, see numbered_frames.hpp) goes
// back unchanged but for the block, 0x200, so the host can check both directions end to end.
// Stops on the done marker (exit 0) or after S seconds without a frame (exit 1).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "shared/bus/open_port.hpp"
#include "tests/tools/canbridge/numbered_frames.hpp"

int main(int argc, char** argv) {
  using namespace muitare;
  if (argc < 2) {
    std::fprintf(stderr, "usage: canbridge-vm-echo IF [--idle-s S]\n");
    return 2;
  }
  int idle_s = 120;
  if (argc >= 4 && std::strcmp(argv[2], "--idle-s") == 0) idle_s = std::atoi(argv[3]);
  bus::ErrorText e;
  // Only the 0x100 block reaches this process (a kernel filter): in the HIL run (tools/vcan-vm/hil) the echo
  // shares vcan0 with the agents and would otherwise wake for every frame of the run.
  bus::PortOptions options;
  options.add_filter(0x100u | CAN_EFF_FLAG, 0x1FFFFF00u | CAN_EFF_FLAG);
  auto port = bus::open_os_port(std::string("socketcan:") + argv[1], options, &e);
  if (port == nullptr) {
    std::fprintf(stderr, "canbridge-vm-echo: %s\n", e.c_str());
    return 2;
  }
  std::fprintf(stderr, "canbridge-vm-echo: echoing on %s\n", argv[1]);
  unsigned long long echoed = 0, failed = 0;
  TimeUs last = bus::monotonic_now_us();
  for (;;) {
    port->wait_readable(200);
    can::Frame f{};
    while (port->receive(f, nullptr) == can::ReceiveResult::kFrame) {
      last = bus::monotonic_now_us();
      if ((f.can_id & 0x1FFFFF00u) != 0x100) continue;
      if (testing::sequence_of(f) == testing::kDoneMarker) {
        std::fprintf(stderr, "canbridge-vm-echo: done, %llu frames echoed, %llu sends failed\n", echoed, failed);
        return failed == 0 ? 0 : 1;
      }
      f.can_id = (f.can_id & ~0x1FFFFF00u) | 0x200;
      if (port->send(f, bus::monotonic_now_us() + 200000) == can::SendResult::kSent) ++echoed;
      else ++failed;
    }
    if (bus::monotonic_now_us() - last > static_cast<TimeUs>(idle_s) * 1000000) {
      std::fprintf(stderr, "canbridge-vm-echo: no frame for %d s, %llu echoed\n", idle_s, echoed);
      return 1;
    }
  }
}
