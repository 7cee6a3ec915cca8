// muitare-canbridge: carries CAN frames (classic and FD) between a bus and a UDP or TCP peer, in
// cannelloni's wire format (see cannelloni_codec.hpp and docs/canbridge.md).
#include <signal.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include "tools/canbridge/bridge.hpp"

namespace {

std::atomic<muitare::canbridge::Bridge*> g_bridge{nullptr};
volatile sig_atomic_t g_stop = 0;

void on_stop(int) {
  g_stop = 1;
  muitare::canbridge::Bridge* b = g_bridge.load();
  if (b != nullptr) b->request_stop();
}
void on_stats(int) {
  muitare::canbridge::Bridge* b = g_bridge.load();
  if (b != nullptr) b->request_stats();
}

int usage(const char* why) {
  if (why != nullptr) std::fprintf(stderr, "muitare-canbridge: %s\n", why);
  std::fprintf(stderr,
               "usage: muitare-canbridge --bus socketcan:IF|bus:NAME --udp|--tcp [--peer HOST:PORT]\n"
               "                         [--listen [ADDR:]PORT] [--allow HOST[,HOST...]] [--queue N]\n"
               "                         [-t|--timeout-us US] [--max-datagram BYTES] [--reconnect-ms MS]\n"
               "                         [--stats-s S]\n"
               "  Carries CAN frames between the bus and a peer in cannelloni's format (UDP format 2, TCP v1).\n"
               "  --udp               datagrams to --peer, received on --listen (both needed)\n"
               "  --tcp               --peer: connect there (and reconnect); --listen: accept one peer\n"
               "  --allow HOSTS       accept only these hosts (default: the peer's host; TCP server: anyone)\n"
               "  --queue N           frames queued per direction before dropping (default 4096)\n"
               "  -t, --timeout-us US UDP batching: a datagram leaves when full or US after its first frame\n"
               "                      (default 0: what one round read;\n"
               "                      cannelloni's default is 100000)\n"
               "  --max-datagram B    UDP payload bytes per datagram (default 1472, cannelloni's)\n"
               "  --reconnect-ms MS   TCP client: pause between connection attempts (default 500)\n"
               "  --stats-s S         statistics to stderr every S seconds (also on SIGUSR1 and at exit)\n"
               "  Exit: 0 after SIGINT/SIGTERM, 1 usage, 2 the bus or the socket cannot be opened.\n");
  return 1;
}

bool parse_number(const char* text, unsigned long long max, unsigned long long& out) {
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(text, &end, 10);
  if (end == text || *end != '\0' || errno != 0 || v > max || text[0] == '-') return false;
  out = v;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace muitare;
  using namespace muitare::canbridge;
  BridgeConfig cfg;
  bool transport_given = false;
  const char* allow = nullptr;
  bus::ErrorText error;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    const bool has_value = i + 1 < argc;
    unsigned long long v = 0;
    if (a == "-h" || a == "--help") return usage(nullptr);
    if (a == "--udp" || a == "--tcp") {
      if (transport_given) return usage("one of --udp or --tcp");
      transport_given = true;
      cfg.transport = a == "--udp" ? Transport::kUdp : Transport::kTcp;
    } else if (a == "--bus" && has_value) {
      cfg.bus = argv[++i];
    } else if (a == "--peer" && has_value) {
      if (!parse_host_port(argv[++i], cfg.peer, &error)) return usage(error.c_str());
      cfg.has_peer = true;
    } else if (a == "--listen" && has_value) {
      if (!parse_listen_address(argv[++i], cfg.listen, &error)) return usage(error.c_str());
      cfg.has_listen = true;
    } else if (a == "--allow" && has_value) {
      allow = argv[++i];
    } else if (a == "--queue" && has_value) {
      if (!parse_number(argv[++i], 10'000'000, v) || v == 0) return usage("--queue takes 1..10000000 frames");
      cfg.queue_frames = v;
    } else if ((a == "-t" || a == "--timeout-us") && has_value) {
      if (!parse_number(argv[++i], 60'000'000, v)) return usage("--timeout-us takes 0..60000000");
      cfg.batch_timeout_us = static_cast<uint32_t>(v);
    } else if (a == "--max-datagram" && has_value) {
      if (!parse_number(argv[++i], kMaxDatagram, v) || v <= kHeaderSize + kMaxEncodedFrame)
        return usage("--max-datagram takes 76..65507 bytes (room for the header and one 64-byte frame)");
      cfg.max_datagram = v;
    } else if (a == "--reconnect-ms" && has_value) {
      if (!parse_number(argv[++i], 600'000, v) || v == 0) return usage("--reconnect-ms takes 1..600000");
      cfg.reconnect_ms = static_cast<uint32_t>(v);
    } else if (a == "--stats-s" && has_value) {
      if (!parse_number(argv[++i], 86'400, v)) return usage("--stats-s takes 0..86400");
      cfg.stats_period_ms = static_cast<uint32_t>(v * 1000);
    } else {
      return usage("unknown option or missing value");
    }
  }
  if (cfg.bus.empty()) return usage("--bus is needed");
  if (!transport_given) return usage("--udp or --tcp is needed");
  if (allow != nullptr && !cfg.allow.add_hosts(allow, &error)) return usage(error.c_str());

  struct sigaction sa {};
  sa.sa_handler = on_stop;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sa.sa_handler = on_stats;
  sigaction(SIGUSR1, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);

  std::unique_ptr<Bridge> bridge = Bridge::open(cfg, stderr, &error);
  if (bridge == nullptr) {
    std::fprintf(stderr, "muitare-canbridge: %s\n", error.c_str());
    return 2;
  }
  g_bridge = bridge.get();
  if (g_stop != 0) bridge->request_stop();
  char local[32], peer[32];
  const sockaddr_in bound = bridge->local_address();
  std::fprintf(stderr, "muitare-canbridge: %s <-> %s%s%s%s%s ready\n", cfg.bus.c_str(),
               cfg.transport == Transport::kUdp ? "udp" : "tcp", cfg.has_peer ? " peer " : "",
               cfg.has_peer ? format_address(cfg.peer, peer, sizeof(peer)) : "", cfg.has_listen ? " listening on " : "",
               cfg.has_listen ? format_address(bound, local, sizeof(local)) : "");
  std::fflush(stderr);
  bridge->run();
  g_bridge = nullptr;
  bridge->print_stats();
  return 0;
}
