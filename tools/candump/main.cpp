// muitare-candump BUS [-n COUNT] [-T MS] [-r]: prints the frames on a bus as candump log lines
// "(sec.usec) iface ID#DATA" (can-utils 2020.11 format, readable by canplayer and log2asc), each
// followed by "  ; <decoded message>" when the protocol catalog knows the frame.
//   -n COUNT  stop after COUNT frames        -T MS  stop after MS milliseconds without a frame
//   -r        raw: no decoded column
// Exit status: 0 done, 1 bad usage, 2 the bus cannot be opened, 3 the bus failed while reading.
#include <signal.h>
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include "shared/bus/open_port.hpp"
#include "shared/bus/text/frame_text.hpp"
#if MUITARE_CANDUMP_DESCRIBE
#include "shared/protocol/messages.hpp"
#endif

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

muitare::TimeUs realtime_us() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<muitare::TimeUs>(ts.tv_sec) * 1000000u + static_cast<muitare::TimeUs>(ts.tv_nsec) / 1000u;
}

int usage(const char* why) {
  if (why != nullptr) std::fprintf(stderr, "muitare-candump: %s\n", why);
  std::fprintf(stderr,
               "usage: muitare-candump BUS [-n COUNT] [-T MS] [-r]\n"
               "  BUS       socketcan:vcan0 | bus:NAME\n"
               "  -n COUNT  stop after COUNT frames\n"
               "  -T MS     stop after MS milliseconds without a frame\n"
               "  -r        no decoded column\n");
  return 1;
}

bool parse_number(const char* text, unsigned long long& out) {
  char* end = nullptr;
  out = std::strtoull(text, &end, 10);
  return end != text && *end == '\0' && text[0] != '-';
}

}  // namespace

int main(int argc, char** argv) {
  using namespace muitare;
  const char* address = nullptr;
  unsigned long long count = 0;  // 0: no limit
  unsigned long long idle_ms = 0;  // 0: no limit
  bool raw = false;
  bus::PortOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "-h" || a == "--help") return usage(nullptr);
    if (a == "-n" || a == "-T") {
      if (i + 1 >= argc) return usage("-n and -T take a number");
      unsigned long long v = 0;
      if (!parse_number(argv[++i], v) || v == 0) return usage("-n and -T take a positive number");
      (a == "-n" ? count : idle_ms) = v;
    } else if (a == "-r") {
      raw = true;
    } else if (!a.empty() && a[0] == '-') {
      return usage("unknown option");
    } else if (address == nullptr) {
      address = argv[i];
    } else {
      return usage("one bus only");
    }
  }
  if (address == nullptr) return usage("a bus address is needed");
  bus::BusAddress parsed;
  bus::ErrorText error;
  if (bus::parse_bus_address(address, parsed, &error) != Status::kOk) {
    std::fprintf(stderr, "muitare-candump: %s\n", error.c_str());
    return 1;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_DFL);
  auto port = bus::open_os_port(parsed, options, &error);
  if (port == nullptr) {
    std::fprintf(stderr, "muitare-candump: %s\n", error.c_str());
    return 2;
  }

  const char* iface = bus::iface_label(parsed);
  unsigned long long printed = 0;
  TimeUs last_frame = bus::monotonic_now_us();
  char line[bus::kFrameTextMax + 128];
  char described[256];
  while (g_stop == 0 && (count == 0 || printed < count)) {
    can::Frame f{};
    const can::ReceiveResult r = port->receive(f, nullptr);
    if (r == can::ReceiveResult::kError) {
      std::fprintf(stderr, "muitare-candump: reading %s failed (the bus went away?)\n", address);
      return 3;
    }
    if (r == can::ReceiveResult::kEmpty) {
      int wait_ms = 200;
      if (idle_ms > 0) {
        const TimeUs since = bus::monotonic_now_us() - last_frame;
        if (since >= idle_ms * 1000) break;
        const TimeUs left_ms = (idle_ms * 1000 - since + 999) / 1000;
        if (left_ms < static_cast<TimeUs>(wait_ms)) wait_ms = static_cast<int>(left_ms);
      }
      port->wait_readable(wait_ms);
      continue;
    }
    last_frame = bus::monotonic_now_us();
    bus::format_log_line(realtime_us(), iface, f, line, sizeof(line));
#if MUITARE_CANDUMP_DESCRIBE
    if (!raw) {
      protocol::describe_frame(f, described, sizeof(described));
      std::printf("%s  ; %s\n", line, described);
    } else {
      std::printf("%s\n", line);
    }
#else
    (void)raw;
    (void)described;
    std::printf("%s\n", line);
#endif
    std::fflush(stdout);
    ++printed;
  }
  return 0;
}
