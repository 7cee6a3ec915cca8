// bench-canbridge: what the bridge costs. Two userspace buses (BusServer threads of this process, the
// same code as muitare-canbus) joined by two bridges (threads running the same Bridge as the tool)
// over loopback. Prints "BENCH <name> <value> <unit>"; MUITARE_BENCH_ONLY (a name prefix) selects.
//   canbridge.<udp|tcp>.frames_per_s      classic 8-byte frames, one way, at most 4000 in flight
//   canbridge.<udp|tcp>.fd_frames_per_s   CAN FD 64-byte frames, the same
//   canbridge.<udp|tcp>.latency_us_p50    one frame at a time, sender on bus A to reader on bus B,
//   canbridge.<udp|tcp>.latency_us_p99    minus the same on one bus: what the bridges add
//   canbridge.udp.latency_t1000_us_p50    the same with a 1 ms batching timeout (-t 1000)
//   canbridge.direct.latency_us_p50       the one-bus baseline itself
// Wall-clock figures: they move with the machine's load.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <sys/socket.h>
#include <unistd.h>

#include "shared/bus/open_port.hpp"
#include "shared/bus/userspace/bus_server.hpp"
#include "tools/canbridge/bridge.hpp"
#include "tests/tools/loopback.hpp"

namespace {

using namespace muitare;
using namespace muitare::canbridge;
using muitare::testing::free_port;
using muitare::testing::loopback;

bool wanted(const std::string& name) {
  const char* only = std::getenv("MUITARE_BENCH_ONLY");
  if (only == nullptr || only[0] == '\0') return true;
  const size_t n = std::strlen(only);
  return name.compare(0, std::min(n, name.size()), only, std::min(n, name.size())) == 0;
}
void report(const std::string& name, double value, const char* unit) {
  if (wanted(name)) std::printf("BENCH %s %.6g %s\n", name.c_str(), value, unit);
  std::fflush(stdout);
}

class BusThread {
 public:
  explicit BusThread(const std::string& name) {
    bus::ErrorText e;
    server_ = bus::BusServer::open(name.c_str(), {}, &e);
    if (server_ == nullptr) {
      std::fprintf(stderr, "bench-canbridge: %s\n", e.c_str());
      std::exit(1);
    }
    thread_ = std::thread([this] { server_->run(); });
  }
  ~BusThread() {
    server_->request_stop();
    thread_.join();
  }

 private:
  std::unique_ptr<bus::BusServer> server_;
  std::thread thread_;
};

class BridgeThread {
 public:
  explicit BridgeThread(const BridgeConfig& cfg) {
    bus::ErrorText e;
    bridge_ = Bridge::open(cfg, stderr, &e);
    if (bridge_ == nullptr) {
      std::fprintf(stderr, "bench-canbridge: %s\n", e.c_str());
      std::exit(1);
    }
    thread_ = std::thread([this] { bridge_->run(); });
  }
  ~BridgeThread() {
    bridge_->request_stop();
    thread_.join();
  }
  bool ready() const { return bridge_->stats().connects > 0; }

 private:
  std::unique_ptr<Bridge> bridge_;
  std::thread thread_;
};

std::unique_ptr<bus::PollablePort> open_bus(const std::string& name) {
  bus::ErrorText e;
  auto p = bus::open_os_port("bus:" + name, bus::PortOptions{}, &e);
  if (p == nullptr) {
    std::fprintf(stderr, "bench-canbridge: %s\n", e.c_str());
    std::exit(1);
  }
  return p;
}

can::Frame frame(uint32_t i, bool fd) {
  can::Frame f{};
  f.can_id = 0x100 | CAN_EFF_FLAG;
  f.len = fd ? 64 : 8;
  f.flags = fd ? CANFD_FDF | CANFD_BRS : 0;
  std::memcpy(f.data, &i, sizeof(i));
  return f;
}

// Frames per second from bus `from` to bus `to`, `n` frames, at most `window` in flight.
double throughput(const std::string& from, const std::string& to, uint32_t n, bool fd) {
  auto tx = open_bus(from);
  auto rx = open_bus(to);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::atomic<uint32_t> got{0};
  const auto t0 = std::chrono::steady_clock::now();
  const auto give_up = t0 + std::chrono::seconds(60);
  std::thread reader([&] {
    while (got < n && std::chrono::steady_clock::now() < give_up) {
      rx->wait_readable(20);
      can::Frame f{};
      while (rx->receive(f, nullptr) == can::ReceiveResult::kFrame) ++got;
    }
  });
  constexpr uint32_t kWindow = 4000;
  for (uint32_t i = 0; i < n && std::chrono::steady_clock::now() < give_up;) {
    if (i - got.load() >= kWindow) {
      std::this_thread::sleep_for(std::chrono::microseconds(100));
      continue;
    }
    if (tx->send(frame(i, fd), bus::monotonic_now_us() + 100000) == can::SendResult::kSent) ++i;
  }
  reader.join();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return got / s;
}

// Latency percentiles (us) of single frames from bus `from` to bus `to`.
void latency(const std::string& from, const std::string& to, int rounds, double& p50, double& p99) {
  auto tx = open_bus(from);
  auto rx = open_bus(to);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::vector<double> us;
  for (int i = 0; i < rounds; ++i) {
    const TimeUs t0 = bus::monotonic_now_us();
    tx->send(frame(static_cast<uint32_t>(i), false), t0 + 100000);
    can::Frame f{};
    bool seen = false;
    while (!seen && bus::monotonic_now_us() < t0 + 1'000'000) {
      rx->wait_readable(100);
      while (rx->receive(f, nullptr) == can::ReceiveResult::kFrame) seen = true;
    }
    if (seen) us.push_back(static_cast<double>(bus::monotonic_now_us() - t0));
  }
  if (us.empty()) {
    p50 = p99 = -1;
    return;
  }
  std::sort(us.begin(), us.end());
  p50 = us[us.size() / 2];
  p99 = us[std::min(us.size() - 1, us.size() * 99 / 100)];
}

BridgeConfig udp_config(const std::string& bus, uint16_t listen, uint16_t peer, uint32_t timeout_us) {
  BridgeConfig c;
  c.bus = "bus:" + bus;
  c.transport = Transport::kUdp;
  c.has_peer = c.has_listen = true;
  c.peer = loopback(peer);
  c.listen = loopback(listen);
  c.batch_timeout_us = timeout_us;
  return c;
}

}  // namespace

int main() {
  const std::string tag = std::to_string(::getpid());
  const std::string a = "bcb" + tag + "a", b = "bcb" + tag + "b";
  BusThread bus_a(a), bus_b(b);
  constexpr int kRounds = 2000;
  double direct50 = 0, direct99 = 0;
  latency(a, a, kRounds, direct50, direct99);
  report("canbridge.direct.latency_us_p50", direct50, "us");

  for (const uint32_t timeout : {0u, 1000u}) {
    const bool main_run = timeout == 0;
    if (!wanted(main_run ? "canbridge.udp" : "canbridge.udp.latency_t1000")) continue;
    const uint16_t pa = free_port(SOCK_DGRAM), pb = free_port(SOCK_DGRAM);
    BridgeThread ba(udp_config(a, pa, pb, timeout)), bb(udp_config(b, pb, pa, timeout));
    if (main_run) {
      if (wanted("canbridge.udp.frames_per_s")) report("canbridge.udp.frames_per_s", throughput(a, b, 100000, false), "frames/s");
      if (wanted("canbridge.udp.fd_frames_per_s"))
        report("canbridge.udp.fd_frames_per_s", throughput(a, b, 50000, true), "frames/s");
    }
    double p50 = 0, p99 = 0;
    latency(a, b, kRounds, p50, p99);
    if (main_run) {
      report("canbridge.udp.latency_us_p50", p50 - direct50, "us");
      report("canbridge.udp.latency_us_p99", p99 - direct99, "us");
    } else {
      report("canbridge.udp.latency_t1000_us_p50", p50 - direct50, "us");
    }
  }

  if (wanted("canbridge.tcp")) {
    const uint16_t port = free_port(SOCK_STREAM);
    BridgeConfig server;
    server.bus = "bus:" + a;
    server.transport = Transport::kTcp;
    server.has_listen = true;
    server.listen = loopback(port);
    BridgeConfig client = server;
    client.bus = "bus:" + b;
    client.has_listen = false;
    client.has_peer = true;
    client.peer = loopback(port);
    client.reconnect_ms = 20;
    BridgeThread bs(server), bc(client);
    for (int i = 0; i < 500 && !(bs.ready() && bc.ready()); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (wanted("canbridge.tcp.frames_per_s")) report("canbridge.tcp.frames_per_s", throughput(a, b, 100000, false), "frames/s");
    if (wanted("canbridge.tcp.fd_frames_per_s"))
      report("canbridge.tcp.fd_frames_per_s", throughput(a, b, 50000, true), "frames/s");
    double p50 = 0, p99 = 0;
    latency(a, b, kRounds, p50, p99);
    report("canbridge.tcp.latency_us_p50", p50 - direct50, "us");
    report("canbridge.tcp.latency_us_p99", p99 - direct99, "us");
  }
  return 0;
}
