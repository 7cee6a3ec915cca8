// bench-bus: throughput of the buses. Prints "BENCH <name> <value> <unit>" lines; MUITARE_BENCH_ONLY
// (a name prefix) selects what runs.
//   bus.canbus.frames_per_s       userspace bus: frames put on the bus per second, 1 sender, 2 readers
//   bus.canbus.deliveries_per_s   the same run: frames handed to clients per second
//   bus.canbus.cpu_us_per_frame   the same run: CPU time (bus thread + the three clients) per frame
//   bus.isotp.userspace_kBps      ISO-TP (CAN FD, TX_DL 64) payload between two clients of the userspace bus
//   bus.isotp.userspace_classic_kBps   the same with classic CAN frames (TX_DL 8)
//   bus.isotp.mem_kBps            ISO-TP payload over the in-process bus in simulated time (CAN FD 1/5 Mbit/s):
//                                 what the timing model lets through
//   bus.isotp.mem_classic_kBps    the same on a classic 1 Mbit/s bus
//   bus.mem.load_percent          bus load during that FD transfer
//   bus.mem.frames_per_wall_s     in-process bus speed: frames simulated per second of wall time
// kB = 1000 bytes. The userspace figures run the BusServer on a thread of this process (the same code
// as the muitare-canbus process) and depend on the machine's load.
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "shared/bus/mem/mem_bus.hpp"
#include "shared/bus/userspace/bus_server.hpp"
#include "shared/bus/userspace/userspace_port.hpp"
#include "shared/protocol/ids.hpp"
#include "shared/protocol/isotp.hpp"

namespace {

using namespace muitare;
namespace isotp = protocol::isotp;

bool wanted(const char* name) {
  const char* only = std::getenv("MUITARE_BENCH_ONLY");
  if (only == nullptr || only[0] == '\0') return true;
  const size_t n = std::strlen(only);
  return std::strncmp(name, only, n) == 0 || std::strncmp(only, name, std::strlen(name)) == 0;
}
bool any_wanted(const char* prefix) {
  const char* only = std::getenv("MUITARE_BENCH_ONLY");
  if (only == nullptr || only[0] == '\0') return true;
  const size_t a = std::strlen(only), b = std::strlen(prefix);
  return std::strncmp(only, prefix, a < b ? a : b) == 0;
}
void report(const char* name, double value, const char* unit) {
  if (wanted(name)) std::printf("BENCH %s %.6g %s\n", name, value, unit);
}
// CPU time of this whole process (bus thread and clients), user + system, in seconds.
double cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) / 1e6;
}
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

class ServerThread {
 public:
  explicit ServerThread(const char* name) {
    bus::ErrorText e;
    server_ = bus::BusServer::open(name, {}, &e);
    if (server_ == nullptr) {
      std::fprintf(stderr, "bench-bus: %s\n", e.c_str());
      std::exit(1);
    }
    thread_ = std::thread([this] { server_->run(); });
  }
  ~ServerThread() {
    server_->request_stop();
    thread_.join();
  }
  void wait_clients(size_t n) {
    for (int i = 0; i < 5000 && server_->client_count() < n; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }

 private:
  std::unique_ptr<bus::BusServer> server_;
  std::thread thread_;
};

std::unique_ptr<bus::UserspaceBusPort> client(const char* name) {
  bus::ErrorText e;
  auto p = bus::UserspaceBusPort::open(name, {}, &e);
  if (p == nullptr) {
    std::fprintf(stderr, "bench-bus: %s\n", e.c_str());
    std::exit(1);
  }
  return p;
}

void bench_canbus_frames(const char* name) {
  ServerThread server(name);
  auto sender = client(name);
  auto r1 = client(name);
  auto r2 = client(name);
  server.wait_clients(3);
  constexpr uint32_t kFrames = 200000;
  constexpr uint32_t kWindow = 1024;  // stay this far ahead of the slower reader (no discards)
  can::Frame f = can::make_frame(0x123456, nullptr, 8, true);
  uint32_t sent = 0, got1 = 0, got2 = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = cpu_seconds();
  while (got1 < kFrames || got2 < kFrames) {
    while (sent < kFrames && sent < std::min(got1, got2) + kWindow) {
      std::memcpy(f.data, &sent, 4);
      if (sender->send(f, bus::monotonic_now_us() + 1000000) != can::SendResult::kSent) break;
      ++sent;
    }
    can::Frame g;
    bool any = false;
    while (r1->receive(g, nullptr) == can::ReceiveResult::kFrame) ++got1, any = true;
    while (r2->receive(g, nullptr) == can::ReceiveResult::kFrame) ++got2, any = true;
    if (!any && seconds_since(t0) > 60) break;
    if (!any) r1->wait_readable(1);
  }
  const double s = seconds_since(t0);
  report("bus.canbus.frames_per_s", kFrames / s, "frames/s");
  report("bus.canbus.deliveries_per_s", 2.0 * kFrames / s, "frames/s");
  // Less sensitive to a loaded machine than the rate: CPU of bus and clients per frame on the bus.
  report("bus.canbus.cpu_us_per_frame", (cpu_seconds() - cpu0) * 1e6 / kFrames, "us");
}

using Ep = isotp::Endpoint<1, 4096>;

isotp::Config config(bool fd) {
  isotp::Config c;
  c.tx_dl = fd ? 64 : 8;
  c.brs = fd;
  c.block_size = 0;
  c.st_min = 0;
  return c;
}

// Two endpoints, node 1 sends `count` messages of `size` bytes to node 0; payload bytes delivered.
template <typename PortA, typename PortB, typename Clock, typename Idle>
size_t isotp_transfer(PortA& pa, PortB& pb, Ep& a, Ep& b, size_t size, size_t count, Clock now_fn, Idle idle) {
  std::vector<uint8_t> msg(size);
  for (size_t i = 0; i < size; ++i) msg[i] = static_cast<uint8_t>(i * 13);
  size_t sent = 0, received = 0, bytes = 0;
  while (received < count) {
    TimeUs now = now_fn();
    if (sent < count && !a.tx_busy(0) && a.send(0, msg.data(), msg.size(), now) == Status::kOk) ++sent;
    can::Frame f;
    TimeUs ts;
    while (pa.receive(f, &ts) == can::ReceiveResult::kFrame) a.on_frame(f, now);
    isotp::RxMessage rx;
    while (pb.receive(f, &ts) == can::ReceiveResult::kFrame) {
      b.on_frame(f, now);
      // Take a completed message at once: the next first frame may already follow it.
      while (b.next_message(rx)) {
        bytes += rx.size;
        ++received;
        b.release(rx.peer);
      }
    }
    a.step(now, pa);
    b.step(now, pb);
    isotp::Event ev;
    while (a.poll_event(ev)) {
      if (ev.result != isotp::NResult::kOk) {
        std::fprintf(stderr, "bench-bus: ISO-TP transfer failed: %s\n", isotp::to_string(ev.result));
        return bytes;
      }
    }
    while (b.poll_event(ev)) {
    }
    if (!idle(a, b)) return bytes;
  }
  return bytes;
}

void bench_isotp_userspace(const char* name, bool fd, const char* metric) {
  ServerThread server(name);
  auto pa = client(name);
  auto pb = client(name);
  server.wait_clients(2);
  const isotp::Config cfg = config(fd);
  auto a = std::make_unique<Ep>(1, cfg);
  auto b = std::make_unique<Ep>(0, cfg);
  const size_t count = fd ? 400 : 100;
  const auto t0 = std::chrono::steady_clock::now();
  const size_t bytes = isotp_transfer(*pa, *pb, *a, *b, 4000, count, [] { return bus::monotonic_now_us(); },
                                      [&](Ep&, Ep&) { return seconds_since(t0) < 60; });
  report(metric, bytes / seconds_since(t0) / 1000.0, "kB/s");
}

void bench_isotp_mem(bool fd) {
  bus::MemBusConfig mc;
  mc.fd_enabled = fd;
  bus::MemBus membus(mc);
  auto pa = membus.attach();
  auto pb = membus.attach();
  const isotp::Config cfg = config(fd);
  auto a = std::make_unique<Ep>(1, cfg);
  auto b = std::make_unique<Ep>(0, cfg);
  const size_t count = fd ? 500 : 100;
  TimeUs t = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const size_t bytes = isotp_transfer(*pa, *pb, *a, *b, 4000, count, [&] { return t; }, [&](Ep& ea, Ep& eb) {
    // Jump to the next thing that can happen: a frame completing or an endpoint timer.
    TimeUs next = membus.next_event_us();
    next = std::min(next, std::max(ea.next_wakeup(), t + 1));
    next = std::min(next, std::max(eb.next_wakeup(), t + 1));
    if (next == UINT64_MAX) return false;
    t = std::max(next, t + 1);
    membus.advance_to(t);
    return true;
  });
  const double wall = seconds_since(t0);
  const double sim_s = static_cast<double>(t) / 1e6;
  report(fd ? "bus.isotp.mem_kBps" : "bus.isotp.mem_classic_kBps", bytes / sim_s / 1000.0, "kB/s");
  if (fd) {
    report("bus.mem.load_percent", membus.load_percent_total(), "%");
    report("bus.mem.frames_per_wall_s", membus.stats().frames / wall, "frames/s");
  }
}

}  // namespace

int main() {
  char name[64];
  std::snprintf(name, sizeof(name), "bench-%d", static_cast<int>(::getpid()));
  if (any_wanted("bus.canbus")) bench_canbus_frames(name);
  if (wanted("bus.isotp.userspace_kBps")) bench_isotp_userspace(name, true, "bus.isotp.userspace_kBps");
  if (wanted("bus.isotp.userspace_classic_kBps")) bench_isotp_userspace(name, false, "bus.isotp.userspace_classic_kBps");
  if (wanted("bus.isotp.mem_kBps") || any_wanted("bus.mem")) bench_isotp_mem(true);
  if (wanted("bus.isotp.mem_classic_kBps")) bench_isotp_mem(false);
  return 0;
}
