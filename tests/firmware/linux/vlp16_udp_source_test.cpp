// The agent's VLP-16 UDP source over loopback: endpoint parsing, scans out of a packet stream with
// reordering, duplicates and garbage between good packets, the counters the stats line prints.
#include "firmware/linux/vlp16_udp_source.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "tests/shared/sensor/vlp16_test_packets.hpp"

using namespace muitare;
using namespace muitare::firmware;
using namespace muitare::firmware::linux_agent;
using sensor::test::make_packet;
using sensor::test::Payload;

namespace {

struct FakeClock : Clock {
  TimeUs t = 1000;
  TimeUs now_us() override { return t; }
};

class Sender {
 public:
  explicit Sender(uint16_t port) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    to_.sin_family = AF_INET;
    to_.sin_port = htons(port);
    to_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~Sender() { ::close(fd_); }
  void send(const Payload& p) {
    ASSERT_EQ(::sendto(fd_, p.data(), p.size(), 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_),
              static_cast<ssize_t>(p.size()));
  }

 private:
  int fd_ = -1;
  sockaddr_in to_{};
};

Payload packet(uint32_t i) {
  return make_packet(5000 + i * 1327, static_cast<uint16_t>(i * 960u % 36000u), 80, 0x37, i);
}

struct Collected {
  size_t scans = 0;
  size_t points = 0;
  std::vector<size_t> points_per_scan{0};
};

// Reads chunks until `idle_ms` passes without any.
void collect(Vlp16UdpSource& src, FakeClock& clock, Collected& c, int idle_ms = 100) {
  for (;;) {
    ScanChunk ch;
    bool any = false;
    while (src.next_chunk(ch)) {
      any = true;
      ++clock.t;
      EXPECT_LE(ch.count, sensor::Vlp16ScanAssembler::kChunkPoints);
      c.points += ch.count;
      c.points_per_scan.back() += ch.count;
      if (ch.end_of_scan) {
        ++c.scans;
        c.points_per_scan.push_back(0);
      }
    }
    if (any) continue;
    pollfd p{src.poll_fd(), POLLIN, 0};
    if (::poll(&p, 1, idle_ms) <= 0) return;
  }
}

}  // namespace

TEST(UdpEndpoint, Parses) {
  UdpEndpoint e;
  ASSERT_EQ(parse_udp_endpoint("2368", e), Status::kOk);
  EXPECT_EQ(e.port, 2368);
  EXPECT_EQ(e.ipv4_host_order, 0u);
  ASSERT_EQ(parse_udp_endpoint("127.0.0.1:2370", e), Status::kOk);
  EXPECT_EQ(e.port, 2370);
  EXPECT_EQ(e.ipv4_host_order, 0x7F000001u);
  ASSERT_EQ(parse_udp_endpoint("0", e), Status::kOk);
  for (const char* bad : {"", ":", "abc", "65536", "99999999", "-1", "2368x", "127.0.0.1:", ":2368", "1.2.3:5",
                          "localhost:2368", "::1:2368", "1.2.3.4.5:80", "300.1.1.1:80"})
    EXPECT_EQ(parse_udp_endpoint(bad, e), Status::kInvalidArgument) << bad;
  EXPECT_EQ(parse_udp_endpoint(nullptr, e), Status::kInvalidArgument);
}

TEST(Vlp16UdpSource, OpenReportsBadEndpointsAndBusyPorts) {
  FakeClock clock;
  Vlp16UdpSource a(clock, {}), b(clock, {});
  char why[128] = {};
  EXPECT_EQ(a.open("nonsense", why, sizeof why), Status::kInvalidArgument);
  EXPECT_NE(std::string(why).find("nonsense"), std::string::npos);
  ASSERT_EQ(a.open("127.0.0.1:0"), Status::kOk);
  EXPECT_NE(a.bound_port(), 0);
  ScanChunk ch;
  EXPECT_FALSE(a.next_chunk(ch));  // nothing sent: non-blocking, no chunk
  // Two agents on one port: the second is refused, not silently starved.
  const std::string taken = "127.0.0.1:" + std::to_string(a.bound_port());
  EXPECT_EQ(b.open(taken.c_str(), why, sizeof why), Status::kIoError);
  EXPECT_NE(std::string(why).find("in use"), std::string::npos) << why;
  // 10.255.255.1 is not an address of this host: bind fails with the OS's reason.
  EXPECT_EQ(b.open("10.255.255.1:0", why, sizeof why), Status::kIoError);
  EXPECT_NE(std::string(why).find("bind"), std::string::npos);
  EXPECT_FALSE(b.next_chunk(ch));
}

TEST(Vlp16UdpSource, ScansOverLoopbackDespiteReorderDuplicatesAndGarbage) {
  FakeClock clock;
  Vlp16UdpSource src(clock, {});
  ASSERT_EQ(src.open("127.0.0.1:0"), Status::kOk);
  Sender tx(src.bound_port());
  std::mt19937 rng(11);
  Collected c;
  // 3 turns (37.5 packets a turn), in bursts of 10 read in between (the receive buffer stays small).
  for (uint32_t i = 0; i < 113; ++i) {
    if (i % 13 == 6) {
      tx.send(packet(i + 1));  // swapped with the next: the later one arrives first
      tx.send(packet(i));      // ... so this one is late and dropped
      ++i;
    } else {
      tx.send(packet(i));
    }
    if (i % 9 == 2) tx.send(packet(i));  // a duplicate
    if (i % 4 == 1) {
      Payload g(1 + rng() % 1500);
      for (auto& b : g) b = static_cast<uint8_t>(rng());
      tx.send(g);
      tx.send(Payload(3000, 0xEE));  // oversize
    }
    if (i % 10 == 9) collect(src, clock, c, 5);
  }
  collect(src, clock, c);
  const sensor::Vlp16Counters& n = src.counters();
  EXPECT_EQ(n.scans, 3u);
  EXPECT_EQ(c.scans, 3u);
  EXPECT_GT(n.out_of_order, 0u);
  EXPECT_GT(n.duplicates, 0u);
  EXPECT_GT(n.rejected_length, 0u);
  EXPECT_GT(src.socket_counters().oversize, 0u);
  EXPECT_EQ(src.socket_counters().datagrams, n.packets);
  EXPECT_EQ(n.accepted + n.out_of_order + n.duplicates + n.rejected(), n.packets);
  EXPECT_EQ(c.points, n.points);
  // A whole turn is 900 firings x 16 lasers less one hole a block; a dropped late packet costs 372.
  for (size_t k = 1; k < 3; ++k) {
    EXPECT_LE(c.points_per_scan[k], 900u * 16 - 450) << k;
    EXPECT_GE(c.points_per_scan[k], 900u * 16 - 450 - 3 * 372) << k;
  }
}

TEST(Vlp16UdpSource, GarbageStreamOnlyCounts) {
  FakeClock clock;
  Vlp16UdpSource src(clock, {});
  ASSERT_EQ(src.open("127.0.0.1:0"), Status::kOk);
  Sender tx(src.bound_port());
  std::mt19937 rng(3);
  for (int i = 0; i < 400; ++i) {
    Payload g(i % 3 == 0 ? 1206 : rng() % 1400);
    for (auto& b : g) b = static_cast<uint8_t>(rng());
    if (i % 3 == 0 && g.size() == 1206) {
      g[1204] = 0x37;  // past the factory bytes: flags or azimuths fail
      g[1205] = 0x22;
    }
    tx.send(g);
    if (i % 50 == 49) {
      Collected c;
      collect(src, clock, c, 5);
      EXPECT_EQ(c.points, 0u);
    }
  }
  Collected c;
  collect(src, clock, c);
  EXPECT_EQ(c.points, 0u);
  EXPECT_EQ(src.counters().accepted, 0u);
  EXPECT_EQ(src.counters().rejected(), src.counters().packets);
  EXPECT_GT(src.counters().packets, 300u);  // most arrived (loopback may drop under load)
}
