// The userspace bus: the BusServer core run on a thread of the test, clients through UserspaceBusPort.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "shared/bus/open_port.hpp"
#include "shared/bus/userspace/bus_server.hpp"
#include "shared/bus/userspace/userspace_port.hpp"
#include "shared/bus/userspace/wire.hpp"

namespace muitare::bus {
namespace {

// A bus name unique to this test process and test, so parallel ctest runs never collide.
std::string unique_name(const char* what) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "t%d-%s", static_cast<int>(::getpid()), what);
  return buf;
}

class RunningBus {
 public:
  explicit RunningBus(const std::string& name, BusServerConfig cfg = {}) : name_(name) {
    ErrorText e;
    server_ = BusServer::open(name.c_str(), cfg, &e);
    EXPECT_NE(server_, nullptr) << e.c_str();
    if (server_) thread_ = std::thread([this] { server_->run(); });
  }
  ~RunningBus() { stop(); }
  // Stops the server thread (the sockets stay open); read stats only after this.
  void stop() {
    if (server_ && thread_.joinable()) {
      server_->request_stop();
      thread_.join();
    }
  }
  BusServer& server() { return *server_; }
  // Waits (bounded) until the server has accepted n clients (connect() returns before accept()).
  void wait_clients(size_t n) {
    for (int i = 0; i < 2000 && server_->client_count() != n; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    ASSERT_EQ(server_->client_count(), n);
  }
  std::unique_ptr<UserspaceBusPort> client(PortOptions o = {}) {
    ErrorText e;
    auto p = UserspaceBusPort::open(name_.c_str(), o, &e);
    EXPECT_NE(p, nullptr) << e.c_str();
    return p;
  }

 private:
  std::string name_;
  std::unique_ptr<BusServer> server_;
  std::thread thread_;
};

can::Frame numbered(uint32_t sender, uint32_t seq) {
  can::Frame f{};
  f.can_id = (sender << 20 | (seq & 0xFFFFF)) | CAN_EFF_FLAG;
  f.len = 8;
  f.flags = CANFD_FDF | CANFD_BRS;
  std::memcpy(f.data, &seq, 4);
  std::memcpy(f.data + 4, &sender, 4);
  return f;
}

TimeUs deadline_in_ms(int ms) { return monotonic_now_us() + static_cast<TimeUs>(ms) * 1000; }

// Receives one frame, waiting at most timeout_ms.
bool receive_wait(UserspaceBusPort& p, can::Frame& f, int timeout_ms = 2000) {
  const TimeUs end = deadline_in_ms(timeout_ms);
  for (;;) {
    const can::ReceiveResult r = p.receive(f, nullptr);
    if (r == can::ReceiveResult::kFrame) return true;
    if (r == can::ReceiveResult::kError) return false;
    const TimeUs now = monotonic_now_us();
    if (now >= end) return false;
    p.wait_readable(static_cast<int>((end - now) / 1000) + 1);
  }
}

TEST(UserspaceBus, ThreeClientsExchange100kFramesInOrderNoneLost) {
  const std::string name = unique_name("three");
  RunningBus bus(name);
  constexpr uint32_t kClients = 3;
  constexpr uint32_t kPerClient = 33334;  // 100002 frames in all
  constexpr uint32_t kWindow = 256;  // each client stays at most this far ahead of what it got from the others
  std::vector<std::unique_ptr<UserspaceBusPort>> ports;
  for (uint32_t i = 0; i < kClients; ++i) ports.push_back(bus.client());
  bus.wait_clients(kClients);
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (uint32_t me = 0; me < kClients; ++me) {
    threads.emplace_back([&, me] {
      UserspaceBusPort& p = *ports[me];
      std::vector<uint32_t> next(kClients, 0);  // next sequence number expected from each sender
      uint32_t sent = 0;
      const TimeUs give_up = deadline_in_ms(60000);
      auto done_receiving = [&] {
        for (uint32_t s = 0; s < kClients; ++s)
          if (s != me && next[s] != kPerClient) return false;
        return true;
      };
      while ((sent < kPerClient || !done_receiving()) && monotonic_now_us() < give_up) {
        uint32_t min_seen = kPerClient;
        for (uint32_t s = 0; s < kClients; ++s)
          if (s != me) min_seen = std::min(min_seen, next[s]);
        if (sent < kPerClient && sent < min_seen + kWindow) {
          if (p.send(numbered(me, sent), deadline_in_ms(1000)) == can::SendResult::kSent) ++sent;
        }
        can::Frame f;
        int got = 0;
        while (got < 64 && p.receive(f, nullptr) == can::ReceiveResult::kFrame) {
          ++got;
          uint32_t seq, sender;
          std::memcpy(&seq, f.data, 4);
          std::memcpy(&sender, f.data + 4, 4);
          if (sender >= kClients || sender == me || seq != next[sender]) {
            ++failures;
            return;
          }
          ++next[sender];
        }
        if (got == 0 && (sent == kPerClient || sent >= min_seen + kWindow)) p.wait_readable(10);
      }
      if (!done_receiving() || sent != kPerClient) ++failures;
    });
  }
  for (auto& t : threads) t.join();
  bus.stop();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(bus.server().stats().frames, kClients * kPerClient);
  EXPECT_EQ(bus.server().stats().discarded, 0u);
  for (auto& p : ports) {
    EXPECT_EQ(p->counters().tx_frames, kPerClient);
    EXPECT_EQ(p->counters().rx_frames, (kClients - 1) * kPerClient);
  }
}

TEST(UserspaceBus, OwnMessagesOnlyWhenAsked) {
  const std::string name = unique_name("echo");
  RunningBus bus(name);
  PortOptions echo;
  echo.receive_own = true;
  auto a = bus.client(echo);
  auto b = bus.client();
  bus.wait_clients(2);
  // a's echo is awaited before b sends: two clients' sockets are read by the bus in whatever order they
  // become readable, so frames sent at once by two clients have no order to assert (a CI run saw b's first).
  ASSERT_EQ(a->send(numbered(1, 1), deadline_in_ms(100)), can::SendResult::kSent);
  can::Frame f;
  ASSERT_TRUE(receive_wait(*a, f));
  EXPECT_EQ(f.data[0], 1);  // its own frame, as asked
  ASSERT_EQ(b->send(numbered(2, 2), deadline_in_ms(100)), can::SendResult::kSent);
  ASSERT_TRUE(receive_wait(*a, f));
  EXPECT_EQ(f.data[0], 2);
  ASSERT_TRUE(receive_wait(*b, f));
  EXPECT_EQ(f.data[0], 1);
  EXPECT_FALSE(receive_wait(*b, f, 50));  // b's own frame does not come back
}

TEST(UserspaceBus, ClientsJoinAndLeave) {
  const std::string name = unique_name("joinleave");
  RunningBus bus(name);
  auto a = bus.client();
  bus.wait_clients(1);
  ASSERT_EQ(a->send(numbered(0, 0), deadline_in_ms(100)), can::SendResult::kSent);  // nobody listens: fine
  auto b = bus.client();
  bus.wait_clients(2);
  ASSERT_EQ(a->send(numbered(0, 1), deadline_in_ms(100)), can::SendResult::kSent);
  can::Frame f;
  ASSERT_TRUE(receive_wait(*b, f));
  EXPECT_EQ(f.data[0], 1);  // b joined after frame 0: it sees only frame 1
  a.reset();                // a leaves
  bus.wait_clients(1);
  auto c = bus.client();
  bus.wait_clients(2);
  ASSERT_EQ(c->send(numbered(2, 7), deadline_in_ms(100)), can::SendResult::kSent);
  ASSERT_TRUE(receive_wait(*b, f));
  EXPECT_EQ(f.data[0], 7);
  for (int round = 0; round < 20; ++round) {  // churn
    auto d = bus.client();
    d->send(numbered(3, 100 + round), deadline_in_ms(100));
  }
  for (int round = 0; round < 20; ++round) {
    if (!receive_wait(*b, f)) break;
  }
  bus.wait_clients(2);
  bus.stop();
  EXPECT_EQ(bus.server().stats().clients_joined, 23u);
  EXPECT_EQ(bus.server().stats().clients_left, 21u);
}

TEST(UserspaceBus, AClientThatDoesNotReadDoesNotBlockTheOthers) {
  const std::string name = unique_name("slow");
  BusServerConfig cfg;
  cfg.client_queue_frames = 512;
  RunningBus bus(name, cfg);
  auto sender = bus.client();
  auto reader = bus.client();
  auto sleeper = bus.client();  // never reads
  bus.wait_clients(3);
  constexpr uint32_t kFrames = 30000;
  uint32_t next = 0;
  uint32_t sent = 0;
  const TimeUs give_up = deadline_in_ms(30000);
  while ((sent < kFrames || next < kFrames) && monotonic_now_us() < give_up) {
    if (sent < kFrames && sent < next + 256 &&
        sender->send(numbered(0, sent), deadline_in_ms(1000)) == can::SendResult::kSent)
      ++sent;
    can::Frame f;
    while (reader->receive(f, nullptr) == can::ReceiveResult::kFrame) {
      uint32_t seq;
      std::memcpy(&seq, f.data, 4);
      ASSERT_EQ(seq, next);
      ++next;
    }
    if (sent >= next + 256) reader->wait_readable(10);
  }
  EXPECT_EQ(next, kFrames);
  bus.stop();
  const auto stats = bus.server().client_stats();
  ASSERT_EQ(stats.size(), 3u);
  EXPECT_EQ(stats[1].discarded, 0u);
  EXPECT_GT(stats[2].discarded, 0u);
  EXPECT_EQ(stats[2].frames_out + stats[2].discarded + stats[2].queued, kFrames);
  EXPECT_EQ(stats[2].queued, cfg.client_queue_frames);
  // What the sleeper got is in order and complete up to where its queue overflowed.
  can::Frame f;
  uint32_t expected = 0;
  while (sleeper->receive(f, nullptr) == can::ReceiveResult::kFrame) {
    uint32_t seq;
    std::memcpy(&seq, f.data, 4);
    ASSERT_EQ(seq, expected);
    ++expected;
  }
  EXPECT_GT(expected, 0u);
}

TEST(UserspaceBus, FiltersApplyInTheBus) {
  const std::string name = unique_name("filter");
  RunningBus bus(name);
  PortOptions o;
  o.add_filter(numbered(1, 0).can_id, 0xFFF00000u | CAN_EFF_FLAG);  // only frames of sender 1
  auto a = bus.client();
  auto b = bus.client(o);
  bus.wait_clients(2);
  a->send(numbered(2, 5), deadline_in_ms(100));
  a->send(numbered(1, 6), deadline_in_ms(100));
  can::Frame f;
  ASSERT_TRUE(receive_wait(*b, f));
  EXPECT_EQ(f.data[0], 6);
  EXPECT_EQ(b->filtered_out(), 0u);  // the bus never sent it the other frame
  bus.stop();
  const auto stats = bus.server().client_stats();
  ASSERT_EQ(stats.size(), 2u);
  EXPECT_EQ(stats[1].filtered, 1u);
  EXPECT_EQ(stats[1].frames_out, 1u);
}

// As on vcan (the kernel filters before a socket's receive queue): a reader that falls behind loses
// nothing to traffic its filters refuse. Before the bus applied filters, frames for other nodes filled
// such a reader's queue and pushed its own out (a canbridge CI run lost 64 of 20000 that way).
TEST(UserspaceBus, FramesOthersWantDoNotFillAFilteredReadersQueue) {
  const std::string name = unique_name("fqueue");
  BusServerConfig cfg;
  cfg.client_queue_frames = 64;
  RunningBus bus(name, cfg);
  PortOptions o;
  o.add_filter(numbered(1, 0).can_id, 0xFFF00000u | CAN_EFF_FLAG);
  auto sender = bus.client();
  auto filtered = bus.client(o);  // does not read until the end
  bus.wait_clients(2);
  constexpr uint32_t kOthers = 5000;
  for (uint32_t i = 0; i < kOthers; ++i) ASSERT_EQ(sender->send(numbered(2, i), deadline_in_ms(1000)), can::SendResult::kSent);
  for (uint32_t i = 0; i < 10; ++i) ASSERT_EQ(sender->send(numbered(1, i), deadline_in_ms(1000)), can::SendResult::kSent);
  can::Frame f;
  for (uint32_t i = 0; i < 10; ++i) {
    ASSERT_TRUE(receive_wait(*filtered, f)) << i;
    uint32_t seq;
    std::memcpy(&seq, f.data, 4);
    EXPECT_EQ(seq, i);
  }
  bus.stop();
  const auto stats = bus.server().client_stats();
  ASSERT_EQ(stats.size(), 2u);
  EXPECT_EQ(stats[1].filtered, kOthers);
  EXPECT_EQ(stats[1].discarded, 0u);
}

TEST(UserspaceBus, AHelloWithTooManyOrCutFiltersIsRefused) {
  const std::string name = unique_name("badhello");
  RunningBus bus(name);
  auto good = bus.client();
  auto raw_client = [&] {
    const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET, 0);
    sockaddr_un addr;
    const socklen_t len = userspace::make_socket_address(name.c_str(), addr);
    EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), len), 0);
    return fd;
  };
  userspace::HelloPacket too_many;
  too_many.head.filter_count = userspace::kMaxHelloFilters + 1;
  const int fd1 = raw_client();
  ::send(fd1, &too_many, sizeof(too_many), 0);  // 17 filters' worth of bytes do not fit the packet
  userspace::HelloPacket cut;
  cut.head.filter_count = 3;
  const int fd2 = raw_client();
  ::send(fd2, &cut, userspace::hello_size(2), 0);  // says 3, carries 2
  bus.wait_clients(3);
  // Refused hellos are malformed packets; those clients then get the defaults (every frame, no echo).
  good->send(numbered(4, 1), deadline_in_ms(100));
  can::Frame f;
  for (int fd : {fd1, fd2}) {
    ssize_t got = -1;
    for (int i = 0; i < 200 && got < 0; ++i) {
      got = ::recv(fd, &f, sizeof(f), MSG_DONTWAIT);
      if (got < 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    EXPECT_EQ(got, static_cast<ssize_t>(sizeof(f)));
  }
  bus.stop();
  EXPECT_EQ(bus.server().stats().malformed, 2u);
  ::close(fd1);
  ::close(fd2);
}

TEST(UserspaceBus, HostilePacketsAreCountedAndDropped) {
  const std::string name = unique_name("hostile");
  RunningBus bus(name);
  auto good = bus.client();
  // A raw client that speaks garbage.
  const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un addr;
  const socklen_t len = userspace::make_socket_address(name.c_str(), addr);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), len), 0);
  bus.wait_clients(2);
  const char junk[3] = {1, 2, 3};
  ::send(fd, junk, sizeof(junk), 0);
  unsigned char big[200] = {};
  ::send(fd, big, sizeof(big), 0);
  can::Frame bad = numbered(0, 1);
  bad.len = 9;  // not an FD length
  ::send(fd, &bad, sizeof(bad), 0);
  can::Frame err = numbered(0, 2);
  err.can_id |= CAN_ERR_FLAG;
  ::send(fd, &err, sizeof(err), 0);
  can::Frame ok = numbered(0, 3);
  ok.len = 1;
  ok.data[5] = 0xAA;  // garbage past len is cleared by the bus
  ::send(fd, &ok, sizeof(ok), 0);
  can::Frame f;
  ASSERT_TRUE(receive_wait(*good, f));
  EXPECT_EQ(f.data[0], 3);
  EXPECT_EQ(f.data[5], 0);
  // An empty packet reads like end-of-connection on SOCK_SEQPACKET: that client is dropped.
  ::send(fd, junk, 0, 0);
  bus.wait_clients(1);
  bus.stop();
  EXPECT_EQ(bus.server().stats().frames, 1u);
  EXPECT_EQ(bus.server().stats().malformed, 4u);
  ::close(fd);
}

TEST(UserspaceBus, ClearErrorsWhenTheBusIsMissingOrTaken) {
  const std::string name = unique_name("missing");
  ErrorText e;
  EXPECT_EQ(UserspaceBusPort::open(name.c_str(), {}, &e), nullptr);
  EXPECT_NE(std::strstr(e.c_str(), "no userspace bus"), nullptr) << e.c_str();
  EXPECT_NE(std::strstr(e.c_str(), "muitare-canbus"), nullptr) << e.c_str();
  RunningBus bus(name);
  EXPECT_EQ(BusServer::open(name.c_str(), {}, &e), nullptr);
  EXPECT_NE(std::strstr(e.c_str(), "already running"), nullptr) << e.c_str();
}

TEST(UserspaceBus, ClientSeesTheBusGoAway) {
  const std::string name = unique_name("goaway");
  std::unique_ptr<UserspaceBusPort> p;
  {
    RunningBus bus(name);
    p = bus.client();
    bus.wait_clients(1);
  }
  can::Frame f;
  EXPECT_EQ(p->receive(f, nullptr), can::ReceiveResult::kError);
  EXPECT_TRUE(p->disconnected());
  EXPECT_EQ(p->send(numbered(0, 0), 0), can::SendResult::kError);
}

TEST(OpenPort, ByAddress) {
  const std::string name = unique_name("open");
  RunningBus bus(name);
  ErrorText e;
  char address[80];
  std::snprintf(address, sizeof(address), "bus:%s", name.c_str());
  auto p = open_os_port(address, {}, &e);
  ASSERT_NE(p, nullptr) << e.c_str();
  EXPECT_EQ(open_os_port("mem:", {}, &e), nullptr);
  EXPECT_NE(std::strstr(e.c_str(), "in-process"), nullptr);
  EXPECT_EQ(open_port("mem:", {}, nullptr, &e), nullptr);
  MemBus mem;
  auto m = open_port("mem:", {}, &mem, &e);
  EXPECT_NE(m, nullptr);
  EXPECT_EQ(open_port("nonsense", {}, &mem, &e), nullptr);
  EXPECT_NE(std::strstr(e.c_str(), "no known scheme"), nullptr);
}

}  // namespace
}  // namespace muitare::bus
