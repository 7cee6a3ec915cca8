// muitare-cansend BUS FRAME...: sends frames written in can-utils syntax (123#DEADBEEF,
// 1F334455#..., 123##1<data> for CAN FD, 123#R for remote) to a bus address (socketcan:IF, bus:NAME).
// Every frame is checked before the first is sent, so a typo sends nothing.
// Exit status: 0 sent, 1 bad usage or frame, 2 the bus cannot be opened, 3 a send failed.
#include <cstdio>
#include <cstring>
#include <vector>

#include "shared/bus/open_port.hpp"
#include "shared/bus/text/frame_text.hpp"

int main(int argc, char** argv) {
  using namespace muitare;
  if (argc < 3 || std::strcmp(argv[1], "-h") == 0 || std::strcmp(argv[1], "--help") == 0) {
    std::fprintf(stderr,
                 "usage: muitare-cansend BUS FRAME...\n"
                 "  BUS    socketcan:vcan0 | bus:NAME\n"
                 "  FRAME  <id>#<data>      classic, 3 hex digits = 11-bit id, 8 = 29-bit id, up to 8 bytes\n"
                 "         <id>#R[len]      remote frame\n"
                 "         <id>##<f><data>  CAN FD, <f> one hex digit of flags (1 = BRS), up to 64 bytes\n"
                 "  data: hex bytes, optionally separated by '.', e.g. 1F334455#11.22.33\n");
    return 1;
  }
  bus::ErrorText error;
  std::vector<can::Frame> frames;
  for (int i = 2; i < argc; ++i) {
    can::Frame f{};
    if (bus::parse_frame_text(argv[i], f, &error) != Status::kOk) {
      std::fprintf(stderr, "muitare-cansend: %s\n", error.c_str());
      return 1;
    }
    frames.push_back(f);
  }
  auto port = bus::open_os_port(argv[1], bus::PortOptions{}, &error);
  if (port == nullptr) {
    std::fprintf(stderr, "muitare-cansend: %s\n", error.c_str());
    return 2;
  }
  for (size_t i = 0; i < frames.size(); ++i) {
    const can::SendResult r = port->send(frames[i], bus::monotonic_now_us() + 1000000);
    if (r != can::SendResult::kSent) {
      std::fprintf(stderr, "muitare-cansend: frame %zu (%s) was not sent: %s\n", i + 1, argv[i + 2],
                   r == can::SendResult::kNoSpace ? "the bus queue stayed full for 1 s" : "the bus reported an error");
      return 3;
    }
  }
  return 0;
}
