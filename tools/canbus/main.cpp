// muitare-canbus NAME: the userspace CAN bus for kernels without CAN (vcan semantics, see
// shared/bus/userspace/bus_server.hpp). Clients reach it as bus:NAME. Runs until SIGINT/SIGTERM,
// then prints what each client sent, got and lost.
#include <signal.h>

#include <atomic>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include "shared/bus/address.hpp"
#include "shared/bus/userspace/bus_server.hpp"

namespace {

std::atomic<muitare::bus::BusServer*> g_server{nullptr};
volatile sig_atomic_t g_signalled = 0;

void on_signal(int) {
  g_signalled = 1;
  muitare::bus::BusServer* s = g_server.load();
  if (s != nullptr) s->request_stop();  // async-signal-safe: an atomic and a write()
}

int usage(const char* why) {
  if (why != nullptr) std::fprintf(stderr, "muitare-canbus: %s\n", why);
  std::fprintf(stderr,
               "usage: muitare-canbus NAME [-q FRAMES] [-c CLIENTS] [-s]\n"
               "  A userspace CAN bus with vcan semantics; clients use the address bus:NAME.\n"
               "  -q FRAMES   frames held per client that does not read, before discarding (default 8192)\n"
               "  -c CLIENTS  most clients at once (default 64)\n"
               "  -s          quiet: no statistics at exit\n");
  return 1;
}

bool parse_count(const char* text, size_t& out) {
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text, &end, 10);
  if (end == text || *end != '\0' || v == 0 || v > 10000000ull) return false;
  out = static_cast<size_t>(v);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace muitare;
  const char* name = nullptr;
  bool quiet = false;
  bus::BusServerConfig cfg;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "-h" || a == "--help") return usage(nullptr);
    if ((a == "-q" || a == "-c") && i + 1 < argc) {
      size_t v = 0;
      if (!parse_count(argv[++i], v)) return usage("-q and -c take a positive number");
      (a == "-q" ? cfg.client_queue_frames : cfg.max_clients) = v;
    } else if (a == "-s") {
      quiet = true;
    } else if (!a.empty() && a[0] == '-') {
      return usage("unknown option");
    } else if (name == nullptr) {
      name = argv[i];
    } else {
      return usage("one bus name only");
    }
  }
  if (name == nullptr) return usage("a bus name is needed");
  // The name must be valid as an address: check it the way clients will.
  std::string_view given = name;
  if (given.substr(0, 4) == "bus:") name += 4;
  char address[96];
  std::snprintf(address, sizeof(address), "bus:%s", name);
  bus::BusAddress parsed;
  bus::ErrorText error;
  if (bus::parse_bus_address(address, parsed, &error) != Status::kOk) return usage(error.c_str());

  // Handlers first: a signal that arrives while the bus opens still stops it cleanly.
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  signal(SIGPIPE, SIG_IGN);
  auto server = bus::BusServer::open(parsed.name, cfg, &error);
  if (server == nullptr) {
    std::fprintf(stderr, "muitare-canbus: %s\n", error.c_str());
    return 2;
  }
  g_server = server.get();
  if (g_signalled != 0) server->request_stop();
  std::fprintf(stderr, "muitare-canbus: bus:%s ready (queue %zu frames per client, %zu clients at most)\n",
               parsed.name, cfg.client_queue_frames, cfg.max_clients);
  const Status s = server->run();
  g_server = nullptr;
  if (!quiet) {
    const bus::BusServerStats& st = server->stats();
    std::fprintf(stderr,
                 "muitare-canbus: bus:%s stopped: %llu frames, %llu deliveries, %llu discarded, %llu malformed, "
                 "%llu clients joined, %llu left\n",
                 parsed.name, static_cast<unsigned long long>(st.frames), static_cast<unsigned long long>(st.deliveries),
                 static_cast<unsigned long long>(st.discarded), static_cast<unsigned long long>(st.malformed),
                 static_cast<unsigned long long>(st.clients_joined), static_cast<unsigned long long>(st.clients_left));
    for (const bus::BusClientStats& c : server->client_stats()) {
      std::fprintf(stderr, "  client %llu: sent %llu, got %llu, filtered %llu, discarded %llu, malformed %llu%s\n",
                   static_cast<unsigned long long>(c.id), static_cast<unsigned long long>(c.frames_in),
                   static_cast<unsigned long long>(c.frames_out), static_cast<unsigned long long>(c.filtered),
                   static_cast<unsigned long long>(c.discarded),
                   static_cast<unsigned long long>(c.malformed), c.receive_own ? " (own echo)" : "");
    }
  }
  if (s != Status::kOk) {
    std::fprintf(stderr, "muitare-canbus: the bus socket failed: %s\n", to_string(s));
    return 3;
  }
  return 0;
}
