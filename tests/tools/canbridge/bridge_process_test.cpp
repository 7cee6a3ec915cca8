// muitare-canbridge as a user runs it, on loopback only: two userspace buses joined by two bridges
// (bus:A <-> bridge <-> UDP/TCP <-> bridge <-> bus:B), hostile datagrams and streams, the allow-list,
// peer restarts, bounded queues, signals and exit codes.
#include <gtest/gtest.h>

#include <atomic>
#include <random>
#include <thread>
#include <vector>

#include "tests/tools/canbridge/bridge_helpers.hpp"
#include "tests/tools/canbridge/numbered_frames.hpp"
#include "tools/canbridge/cannelloni_codec.hpp"

namespace muitare::testing {
namespace {

using canbridge::DatagramBuilder;

std::string bus_name(const char* what) { return "cb" + std::to_string(::getpid()) + what; }

std::unique_ptr<Child> start_bus(const std::string& name) {
  auto c = std::make_unique<Child>(std::vector<std::string>{tool("muitare-canbus"), name, "-s"}, "bus-" + name);
  EXPECT_TRUE(wait_bus_sockets(name, 1)) << c->err();
  return c;
}

std::unique_ptr<Child> start_bridge(const std::vector<std::string>& args, const std::string& tag) {
  std::vector<std::string> argv = {tool("muitare-canbridge")};
  argv.insert(argv.end(), args.begin(), args.end());
  static int serial = 0;  // a restarted bridge must not share (and lose) its predecessor's output files
  auto c = std::make_unique<Child>(argv, tag + "-" + std::to_string(++serial));
  EXPECT_TRUE(wait_for_text(*c, " ready")) << c->err();
  return c;
}

std::string loop(uint16_t port) { return "127.0.0.1:" + std::to_string(port); }

struct Flow {
  std::atomic<uint32_t> received{0};
  std::atomic<uint32_t> out_of_order{0};
  std::atomic<uint32_t> corrupt{0};
};

std::unique_ptr<bus::PollablePort> open_filtered(const std::string& bus, uint32_t base) {
  bus::PortOptions o;
  o.add_filter(base | CAN_EFF_FLAG, 0x1FFFFF00u | CAN_EFF_FLAG);
  bus::ErrorText e;
  auto p = bus::open_os_port("bus:" + bus, o, &e);
  EXPECT_NE(p, nullptr) << e.c_str();
  return p;
}

// Sends n numbered frames on bus `from` and receives them on bus `to`, at most `window` in flight.
// A bus delivers a frame only to clients it has already accepted, so the sender first repeats a sync
// frame until the receiver has seen one (the reader, the bridges and both buses are then all joined).
void run_flow(const std::string& from, const std::string& to, uint32_t base, uint32_t n, uint32_t window, Flow& flow,
              int timeout_ms) {
  auto tx = open_bus(from);
  auto rx = open_filtered(to, base);
  ASSERT_NE(tx, nullptr);
  ASSERT_NE(rx, nullptr);
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  std::atomic<bool> synced{false};
  std::thread receiver([&] {
    uint32_t expect = 0;
    while (flow.received < n && std::chrono::steady_clock::now() < end) {
      rx->wait_readable(20);
      can::Frame f{};
      while (rx->receive(f, nullptr) == can::ReceiveResult::kFrame) {
        uint32_t seq = 0;
        std::memcpy(&seq, f.data, sizeof(seq));
        if (seq == kSyncMarker) {
          synced = true;
          continue;
        }
        if (seq != expect) ++flow.out_of_order;
        const can::Frame want = numbered(base, seq);
        if (std::memcmp(&f, &want, sizeof(f)) != 0) ++flow.corrupt;
        expect = seq + 1;
        ++flow.received;
      }
    }
  });
  while (!synced && std::chrono::steady_clock::now() < end) {
    tx->send(numbered(base, kSyncMarker), bus::monotonic_now_us() + 100000);
    std::this_thread::sleep_for(std::chrono::milliseconds(3));
  }
  for (uint32_t i = 0; i < n && std::chrono::steady_clock::now() < end;) {
    if (i - flow.received.load() >= window) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      continue;
    }
    if (tx->send(numbered(base, i), bus::monotonic_now_us() + 100000) == can::SendResult::kSent) ++i;
  }
  receiver.join();
}

class UdpBridges : public ::testing::Test {
 protected:
  void SetUp() override {
    a_ = bus_name("a");
    b_ = bus_name("b");
    bus_a_ = start_bus(a_);
    bus_b_ = start_bus(b_);
    port_a_ = free_port(SOCK_DGRAM);
    port_b_ = free_port(SOCK_DGRAM);
    bridge_a_ = start_a({});
    bridge_b_ = start_b();
  }
  std::unique_ptr<Child> start_a(const std::vector<std::string>& extra) {
    std::vector<std::string> args = {"--bus", "bus:" + a_, "--udp", "--peer", loop(port_b_), "--listen", loop(port_a_)};
    args.insert(args.end(), extra.begin(), extra.end());
    return start_bridge(args, "bridge-a");
  }
  std::unique_ptr<Child> start_b() {
    return start_bridge({"--bus", "bus:" + b_, "--udp", "--peer", loop(port_a_), "--listen", loop(port_b_)}, "bridge-b");
  }
  // One frame each way, to show the bridges still work.
  void expect_both_ways(int timeout_ms = 5000) {
    Flow ab, ba;
    run_flow(a_, b_, 0x100, 1, 1, ab, timeout_ms);
    run_flow(b_, a_, 0x200, 1, 1, ba, timeout_ms);
    EXPECT_EQ(ab.received, 1u);
    EXPECT_EQ(ba.received, 1u);
  }

  std::string a_, b_;
  std::unique_ptr<Child> bus_a_, bus_b_, bridge_a_, bridge_b_;
  uint16_t port_a_ = 0, port_b_ = 0;
};

TEST_F(UdpBridges, CarryFramesBothWaysInOrderUnderLoad) {
  constexpr uint32_t kFrames = 20000;
  Flow ab, ba;
  std::thread t1([&] { run_flow(a_, b_, 0x100, kFrames, 2000, ab, 60000); });
  std::thread t2([&] { run_flow(b_, a_, 0x200, kFrames, 2000, ba, 60000); });
  t1.join();
  t2.join();
  const std::string sa = bridge_stats(*bridge_a_);
  const std::string sb = bridge_stats(*bridge_b_);
  EXPECT_EQ(ab.received, kFrames) << sa << sb;
  EXPECT_EQ(ba.received, kFrames) << sa << sb;
  EXPECT_EQ(ab.out_of_order + ba.out_of_order, 0u);
  EXPECT_EQ(ab.corrupt + ba.corrupt, 0u);
  EXPECT_GE(stat_value(sa, "net_tx"), kFrames) << sa;  // and the sync frames
  EXPECT_GE(stat_value(sa, "bus_tx"), kFrames) << sa;
  EXPECT_EQ(stat_value(sa, "malformed"), 0) << sa;
  EXPECT_EQ(stat_value(sa, "seq_gaps"), 0) << sa;
  // Batching: many frames per datagram under load.
  EXPECT_LT(stat_value(sa, "net_tx_datagrams"), kFrames / 2) << sa;
}

TEST_F(UdpBridges, HostileDatagramsAreRejectedAndCounted) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to = loopback(port_a_);
  auto send_bytes = [&](const std::vector<uint8_t>& d) {
    ::sendto(fd, d.data(), d.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to));
  };
  const std::vector<uint8_t> good = {0x02, 0x00, 0x01, 0x00, 0x01, 0x00, 0x00, 0x01, 0x23, 0x02, 0xAA, 0xBB};
  std::vector<uint8_t> d;
  send_bytes({0x02, 0x00});                          // truncated header
  d = good; d[0] = 3; send_bytes(d);                 // wrong version
  d = good; d[1] = 2; send_bytes(d);                 // wrong op code (NACK)
  d = good; d[4] = 2; send_bytes(d);                 // count 2, one frame
  d = good; d[9] = 0x80 | 65; send_bytes(d);         // length > 64
  d = good; d.resize(11); send_bytes(d);             // frame cut short
  int expected = 6;
  std::mt19937 rng(99);
  std::vector<can::Frame> scratch(canbridge::kMaxFramesPerDatagram);
  int random_ok = 0;
  for (int i = 0; i < 300; ++i) {
    d.resize(1 + rng() % 300);
    for (auto& b : d) b = static_cast<uint8_t>(rng());
    if (i % 3 == 0) { d[0] = 2; if (d.size() > 1) d[1] = 0; }  // some reach the frame parser
    if (canbridge::decode_datagram(d.data(), d.size(), scratch.data(), scratch.size()).error == canbridge::DecodeError::kNone)
      ++random_ok;
    else
      ++expected;
    send_bytes(d);
    if (i % 50 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));  // stay within socket buffers
  }
  ::close(fd);
  std::string s;
  for (int i = 0; i < 100 && stat_value(s, "malformed") < expected; ++i) {
    s = bridge_stats(*bridge_a_);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(stat_value(s, "malformed"), expected) << s;
  EXPECT_NE(s.find("truncated_header:"), std::string::npos) << s;
  EXPECT_NE(s.find("wrong_version:"), std::string::npos) << s;
  EXPECT_NE(s.find("wrong_op_code:"), std::string::npos) << s;
  EXPECT_NE(s.find("truncated_frame:"), std::string::npos) << s;
  EXPECT_NE(s.find("bad_length:"), std::string::npos) << s;
  EXPECT_EQ(stat_value(s, "net_rx_datagrams"), random_ok) << s;
  EXPECT_EQ(bridge_a_->wait(0), -1) << "the bridge died: " << bridge_a_->err();
  expect_both_ways();
}

std::vector<uint8_t> one_frame_datagram(uint32_t can_id) {
  uint8_t buf[64];
  DatagramBuilder b(buf, sizeof(buf));
  can::Frame f{};
  f.can_id = can_id;
  f.len = 1;
  f.data[0] = 0x5A;
  b.add(f);
  return std::vector<uint8_t>(b.data(), b.data() + b.size());
}

// Sends `d` from a socket bound to `from_ip` to 127.0.0.1:port.
void send_from(const char* from_ip, uint16_t port, const std::vector<uint8_t>& d) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in from{};
  from.sin_family = AF_INET;
  inet_pton(AF_INET, from_ip, &from.sin_addr);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&from), sizeof(from)), 0);
  sockaddr_in to = loopback(port);
  ::sendto(fd, d.data(), d.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to));
  ::close(fd);
}

TEST_F(UdpBridges, DatagramsFromHostsOutsideTheAllowListAreDropped) {
  auto rx = open_bus(a_);
  ASSERT_TRUE(wait_bus_sockets(a_, 3));
  // Default allow-list: the peer's host only. UDP promises nothing (a clean-clone CI run once lost the
  // first pair under load), so the pair is sent again until the allowed frame arrives; every pair the
  // bridge got adds one drop and one frame on the bus.
  can::Frame f{};
  bool got_first = false;
  for (int attempt = 0; attempt < 3 && !got_first; ++attempt) {
    send_from("127.0.0.3", port_a_, one_frame_datagram(0x301));
    send_from("127.0.0.1", port_a_, one_frame_datagram(0x302));
    got_first = rx->wait_readable(3000);
  }
  ASSERT_TRUE(got_first) << bridge_stats(*bridge_a_);
  ASSERT_EQ(rx->receive(f, nullptr), can::ReceiveResult::kFrame);
  EXPECT_EQ(f.can_id, 0x302u);  // the one from outside never reached the bus
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  while (rx->receive(f, nullptr) == can::ReceiveResult::kFrame) EXPECT_EQ(f.can_id, 0x302u);  // late repeats
  const std::string s = bridge_stats(*bridge_a_);
  EXPECT_GE(stat_value(s, "not_allowed"), 1) << s;
  EXPECT_EQ(stat_value(s, "not_allowed"), stat_value(s, "bus_tx")) << s;

  // An explicit allow-list replaces the default.
  bridge_a_->signal(SIGTERM);
  ASSERT_EQ(bridge_a_->wait(5000), 0);
  bridge_a_ = start_a({"--allow", "127.0.0.3,localhost"});
  send_from("127.0.0.2", port_a_, one_frame_datagram(0x303));
  // UDP promises nothing: under heavy machine load one retry is allowed (seen once in ~40 runs).
  bool got = false;
  for (int attempt = 0; attempt < 2 && !got; ++attempt) {
    send_from("127.0.0.3", port_a_, one_frame_datagram(0x304));
    got = rx->wait_readable(3000);
  }
  ASSERT_TRUE(got) << bridge_stats(*bridge_a_);
  ASSERT_EQ(rx->receive(f, nullptr), can::ReceiveResult::kFrame);
  EXPECT_EQ(f.can_id, 0x304u);
  const std::string s2 = bridge_stats(*bridge_a_);
  EXPECT_EQ(stat_value(s2, "not_allowed"), 1) << s2;
}

TEST_F(UdpBridges, KeepSendingWhileThePeerRestarts) {
  expect_both_ways();
  bridge_b_->signal(SIGKILL);
  bridge_b_->wait(5000);
  // Frames sent now are lost on the way (nobody listens), the sending bridge goes on.
  auto tx = open_bus(a_);
  for (uint32_t i = 0; i < 50; ++i) tx->send(numbered(0x100, i), bus::monotonic_now_us() + 100000);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(bridge_a_->wait(0), -1) << bridge_a_->err();
  bridge_b_ = start_b();
  expect_both_ways();
}

TEST_F(UdpBridges, CarryOnWhenABusProcessRestarts) {
  expect_both_ways();
  bus_b_->signal(SIGKILL);
  bus_b_->wait(5000);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the bridge notices, keeps running
  EXPECT_EQ(bridge_b_->wait(0), -1) << bridge_b_->err();
  bus_b_ = start_bus(b_);
  ASSERT_TRUE(wait_bus_sockets(b_, 2, 5000));  // the bridge's port rejoined by itself
  expect_both_ways();
}

TEST_F(UdpBridges, BoundedQueueDropsAndCountsWhatDoesNotFit) {
  // A 1 s batching timeout holds frames in the bus->network queue of 16: the rest are dropped.
  bridge_a_->signal(SIGTERM);
  ASSERT_EQ(bridge_a_->wait(5000), 0);
  bridge_a_ = start_a({"--queue", "16", "--timeout-us", "1000000"});
  auto rx = open_filtered(b_, 0x100);
  auto tx = open_bus(a_);
  ASSERT_TRUE(wait_bus_sockets(a_, 3));  // the listener, the new bridge and the sender, all accepted
  ASSERT_TRUE(wait_bus_sockets(b_, 3));
  for (uint32_t i = 0; i < 40; ++i) {
    can::Frame f = numbered(0x100, 2 * i);  // classic: 16 of them fit one datagram easily
    ASSERT_EQ(tx->send(f, bus::monotonic_now_us() + 100000), can::SendResult::kSent);
  }
  int got = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (got < 16 && std::chrono::steady_clock::now() < end) {
    rx->wait_readable(50);
    can::Frame f{};
    while (rx->receive(f, nullptr) == can::ReceiveResult::kFrame) ++got;
  }
  EXPECT_EQ(got, 16);
  const std::string s = bridge_stats(*bridge_a_);
  EXPECT_EQ(stat_value(s, "dropped_to_net"), 24) << s;
  EXPECT_EQ(stat_value(s, "net_tx_datagrams"), 1) << s;  // the 16 left together, at the timeout
}

TEST_F(UdpBridges, StopCleanlyOnSigtermAndSigintWithFinalStats) {
  bridge_a_->signal(SIGTERM);
  bridge_b_->signal(SIGINT);
  EXPECT_EQ(bridge_a_->wait(5000), 0);
  EXPECT_EQ(bridge_b_->wait(5000), 0);
  EXPECT_NE(bridge_a_->err().find(" stats "), std::string::npos);
  EXPECT_NE(bridge_b_->err().find(" stats "), std::string::npos);
}

TEST(CanbridgeCli, UsageErrorsAndAMissingBus) {
  std::string err;
  EXPECT_EQ(run({tool("muitare-canbridge")}, "cli0", nullptr, &err), 1);
  EXPECT_EQ(run({tool("muitare-canbridge"), "--bus", "bus:x", "--udp", "--tcp"}, "cli1", nullptr, &err), 1);
  EXPECT_EQ(run({tool("muitare-canbridge"), "--bus", "bus:x", "--udp", "--peer", "127.0.0.1:0"}, "cli2", nullptr, &err), 1);
  EXPECT_EQ(run({tool("muitare-canbridge"), "--bus", "bus:x", "--udp", "--peer", "nohost.invalid:5"}, "cli3", nullptr, &err), 1);
  EXPECT_EQ(run({tool("muitare-canbridge"), "--bus", "bus:x", "--udp", "--queue", "0"}, "cli4", nullptr, &err), 1);
  EXPECT_EQ(run({tool("muitare-canbridge"), "--bus", "bus:x", "--tcp", "--listen", "99999"}, "cli5", nullptr, &err), 1);
  EXPECT_EQ(run({tool("muitare-canbridge"), "--bus", "bus:x", "--udp", "--max-datagram", "75"}, "cli9", nullptr, &err), 1);
  EXPECT_EQ(run({tool("muitare-canbridge"), "--bus", "bus:x", "--udp", "-t", "-1"}, "cli10", nullptr, &err), 1);
  EXPECT_EQ(run({tool("muitare-canbridge"), "--bus", "bus:x", "--udp", "--bogus"}, "cli11", nullptr, &err), 1);
  EXPECT_EQ(run({tool("muitare-canbridge"), "--bus", "bus:" + bus_name("none"), "--udp", "--peer", "127.0.0.1:9",
                 "--listen", "0"},
                "cli6", nullptr, &err),
            2);
  EXPECT_NE(err.find("muitare-canbus"), std::string::npos) << err;  // says to start the bus
  const std::string name = bus_name("cli");
  auto bus = start_bus(name);
  EXPECT_EQ(run({tool("muitare-canbridge"), "--bus", "bus:" + name, "--udp", "--peer", "127.0.0.1:9"}, "cli7", nullptr,
                &err),
            2);  // UDP needs --listen
  EXPECT_EQ(run({tool("muitare-canbridge"), "--bus", "bus:" + name, "--tcp", "--peer", "127.0.0.1:9", "--listen", "0"},
                "cli8", nullptr, &err),
            2);  // TCP: one or the other
}

// ---- TCP ----------------------------------------------------------------------------------------------

class TcpBridges : public ::testing::Test {
 protected:
  void SetUp() override {
    a_ = bus_name("ta");
    b_ = bus_name("tb");
    bus_a_ = start_bus(a_);
    bus_b_ = start_bus(b_);
    port_ = free_port(SOCK_STREAM);
    server_ = start_server();
    client_ = start_client();
    ASSERT_TRUE(wait_for_text(*client_, "tcp connected", 1)) << client_->err();
    ASSERT_TRUE(wait_for_text(*server_, "tcp connected", 1)) << server_->err();
  }
  std::unique_ptr<Child> start_server() {
    return start_bridge({"--bus", "bus:" + a_, "--tcp", "--listen", loop(port_)}, "tcp-server");
  }
  std::unique_ptr<Child> start_client() {
    return start_bridge({"--bus", "bus:" + b_, "--tcp", "--peer", loop(port_), "--reconnect-ms", "100"}, "tcp-client");
  }
  void transfer(uint32_t n) {
    Flow ab, ba;
    std::thread t1([&] { run_flow(a_, b_, 0x100, n, 1000, ab, 30000); });
    std::thread t2([&] { run_flow(b_, a_, 0x200, n, 1000, ba, 30000); });
    t1.join();
    t2.join();
    EXPECT_EQ(ab.received, n);
    EXPECT_EQ(ba.received, n);
    EXPECT_EQ(ab.out_of_order + ba.out_of_order + ab.corrupt + ba.corrupt, 0u);
  }

  std::string a_, b_;
  std::unique_ptr<Child> bus_a_, bus_b_, server_, client_;
  uint16_t port_ = 0;
};

TEST_F(TcpBridges, CarryFramesBothWaysInOrderUnderLoad) { transfer(20000); }

TEST_F(TcpBridges, TheClientReconnectsAfterTheServerRestarts) {
  transfer(500);
  server_->signal(SIGKILL);
  server_->wait(5000);
  ASSERT_TRUE(wait_for_text(*client_, "closed by", 1)) << client_->err();
  server_ = start_server();
  ASSERT_TRUE(wait_for_text(*client_, "tcp connected", 2, 10000)) << client_->err();
  ASSERT_TRUE(wait_for_text(*server_, "tcp connected", 1)) << server_->err();
  transfer(500);
  const std::string s = bridge_stats(*client_);
  EXPECT_EQ(stat_value(s, "connects"), 2) << s;
  EXPECT_EQ(stat_value(s, "disconnects"), 1) << s;
}

TEST_F(TcpBridges, TheServerTakesTheRestartedClient) {
  transfer(200);
  client_->signal(SIGKILL);
  client_->wait(5000);
  client_ = start_client();
  ASSERT_TRUE(wait_for_text(*client_, "tcp connected", 1)) << client_->err();
  ASSERT_TRUE(wait_for_text(*server_, "tcp connected", 2)) << server_->err();
  transfer(200);
}

TEST_F(TcpBridges, HostileStreamsAreDroppedAndCounted) {
  auto connect_raw = [&] {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in to = loopback(port_);
    EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&to), sizeof(to)), 0);
    return fd;
  };
  // A stranger replaces the client's connection (a restarted peer would), then misbehaves.
  int fd = connect_raw();
  const char junk[] = "GET / HTTP/1.0\r\n\r\n";
  ::send(fd, junk, sizeof(junk) - 1, MSG_NOSIGNAL);
  ASSERT_TRUE(wait_for_text(*server_, "bad_hello", 1)) << server_->err();
  ::close(fd);
  fd = connect_raw();
  std::vector<uint8_t> s(canbridge::kTcpHello, canbridge::kTcpHello + canbridge::kTcpHelloSize);
  const uint8_t bad[] = {0x00, 0x00, 0x01, 0x23, 0x80 | 100, 0x00};
  s.insert(s.end(), bad, bad + sizeof(bad));
  ::send(fd, s.data(), s.size(), MSG_NOSIGNAL);
  ASSERT_TRUE(wait_for_text(*server_, "bad_length", 1)) << server_->err();
  ::close(fd);
  const std::string st = bridge_stats(*server_);
  EXPECT_EQ(stat_value(st, "malformed"), 2) << st;
  EXPECT_EQ(server_->wait(0), -1) << server_->err();
  // The real client comes back by itself (its connection was replaced, so it reconnects).
  ASSERT_TRUE(wait_for_text(*client_, "tcp connected", 2, 10000)) << client_->err();
  transfer(100);
}

TEST_F(TcpBridges, ConnectionsFromOutsideTheAllowListAreRefused) {
  server_->signal(SIGTERM);
  ASSERT_EQ(server_->wait(5000), 0);
  server_ = start_bridge({"--bus", "bus:" + a_, "--tcp", "--listen", loop(port_), "--allow", "127.0.0.2"}, "tcp-server2");
  ASSERT_TRUE(wait_for_text(*server_, "refused a connection", 1, 10000)) << server_->err();
  const std::string st = bridge_stats(*server_);
  EXPECT_GE(stat_value(st, "not_allowed"), 1) << st;
  EXPECT_EQ(stat_value(st, "connects"), 0) << st;
}

TEST(TcpBridge, FramesWithoutAPeerAreDroppedAndCounted) {
  const std::string name = bus_name("np");
  auto bus = start_bus(name);
  const uint16_t closed = free_port(SOCK_STREAM);
  auto client = start_bridge({"--bus", "bus:" + name, "--tcp", "--peer", loop(closed), "--reconnect-ms", "50"}, "tcp-np");
  ASSERT_TRUE(wait_for_text(*client, "cannot connect", 1)) << client->err();
  auto tx = open_bus(name);
  for (uint32_t i = 0; i < 10; ++i) tx->send(numbered(0x100, i), bus::monotonic_now_us() + 100000);
  std::string s;
  for (int i = 0; i < 100 && stat_value(s, "dropped_no_peer") < 10; ++i) s = bridge_stats(*client);
  EXPECT_EQ(stat_value(s, "dropped_no_peer"), 10) << s;
  EXPECT_GE(stat_value(s, "connect_failures"), 1) << s;
  EXPECT_EQ(count_of(client->err(), "cannot connect"), 1) << "one log line per series of failures";
}

}  // namespace
}  // namespace muitare::testing
