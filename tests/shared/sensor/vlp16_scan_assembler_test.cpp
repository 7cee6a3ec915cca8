// Scan assembly from VLP-16 packets: scan ends at the azimuth wrap (also inside a packet), duplicates,
// late packets, garbage between good packets, gaps, the hour wrap of the timestamps, a full buffer.
#include "shared/sensor/vlp16_scan_assembler.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "tests/shared/sensor/vlp16_test_packets.hpp"

using namespace muitare;
using namespace muitare::sensor;
using test::make_packet;
using test::Payload;

namespace {

// A head turning at `step` centidegrees a block; packet i starts at azimuth i * 12 * step, 1327 us apart.
struct Stream {
  uint16_t step = 80;
  uint32_t t0 = 1000;
  Payload packet(uint32_t i) const {
    return make_packet(t0 + i * 1327, static_cast<uint16_t>((i * 12u * step) % 36000u), step, 0x37, i);
  }
};

struct Collected {
  std::vector<std::vector<LidarPoint>> scans{1};  // scans[k]: points of scan k (the last one open)
  int chunks = 0;
};

void drain(Vlp16ScanAssembler& a, Collected& c, bool flush) {
  PointChunk ch;
  while (a.take(ch, flush)) {
    ++c.chunks;
    c.scans.back().insert(c.scans.back().end(), ch.points, ch.points + ch.count);
    if (ch.end_of_scan) c.scans.emplace_back();
  }
}

void feed(Vlp16ScanAssembler& a, Collected& c, const Payload& p, TimeUs now = 0) {
  drain(a, c, false);
  a.add(p.data(), p.size(), now);
  drain(a, c, false);
}

bool same_points(const std::vector<LidarPoint>& x, const std::vector<LidarPoint>& y) {
  if (x.size() != y.size()) return false;
  for (size_t i = 0; i < x.size(); ++i)
    if (x[i].x != y[i].x || x[i].y != y[i].y || x[i].z != y[i].z || x[i].ring != y[i].ring ||
        x[i].azimuth_cdeg != y[i].azimuth_cdeg)
      return false;
  return true;
}

}  // namespace

TEST(Vlp16Assembler, ScanEndsAtTheAzimuthWrapInsideAPacket) {
  // 80 cdeg a block: 360 deg = 450 blocks = 37.5 packets: the wrap falls in the middle of packet 37.
  Vlp16ScanAssembler a;
  Collected c;
  const Stream s;
  for (uint32_t i = 0; i < 80; ++i) feed(a, c, s.packet(i), i);
  drain(a, c, true);
  EXPECT_EQ(a.counters().scans, 2u);
  ASSERT_EQ(c.scans.size(), 3u);
  // Scan 0: firings of blocks 0..449 = 900 firings; 16 returns each but one hole every second firing.
  EXPECT_EQ(c.scans[0].size(), 900u * 16 - 450);
  EXPECT_EQ(c.scans[1].size(), 900u * 16 - 450);
  // The first scan runs from sensor azimuth 0 to the last firing before the wrap (upright: S azimuth
  // is 36000 - sensor azimuth).
  EXPECT_EQ(c.scans[0].front().azimuth_cdeg, 0);
  EXPECT_EQ(c.scans[0].back().azimuth_cdeg, 40);      // sensor 35960
  EXPECT_EQ(c.scans[1].front().azimuth_cdeg, 0);      // sensor 0, the second half of packet 37
  EXPECT_EQ(a.counters().accepted, 80u);
  EXPECT_EQ(a.counters().rejected(), 0u);
  EXPECT_EQ(a.counters().points, a.counters().accepted * 384u - a.counters().no_returns);
}

TEST(Vlp16Assembler, DuplicatesLatePacketsAndGarbageChangeNothing) {
  const Stream s;
  Vlp16ScanAssembler clean_a;
  Collected clean;
  for (uint32_t i = 0; i < 120; ++i) feed(clean_a, clean, s.packet(i));
  drain(clean_a, clean, true);

  Vlp16ScanAssembler a;
  Collected c;
  std::mt19937 rng(5);
  Payload late;
  for (uint32_t i = 0; i < 120; ++i) {
    feed(a, c, s.packet(i));
    if (i % 7 == 3) feed(a, c, s.packet(i));  // duplicated datagram
    if (i % 11 == 5) late = s.packet(i);
    if (i % 11 == 7) feed(a, c, late);  // arrives two packets late (swapped order)
    if (i % 5 == 0) {                   // garbage between good packets
      Payload g(rng() % 1300);
      for (auto& b : g) b = static_cast<uint8_t>(rng());
      feed(a, c, g);
      feed(a, c, Payload(1206, 0));
      Payload short_one = s.packet(i + 1);
      short_one.resize(600);
      feed(a, c, short_one);
    }
  }
  drain(a, c, true);
  ASSERT_EQ(c.scans.size(), clean.scans.size());
  for (size_t k = 0; k < c.scans.size(); ++k) EXPECT_TRUE(same_points(c.scans[k], clean.scans[k])) << k;
  const Vlp16Counters& n = a.counters();
  EXPECT_EQ(n.accepted, 120u);
  EXPECT_EQ(n.duplicates, 17u);  // i = 3, 10, ..., 115
  EXPECT_EQ(n.out_of_order, 11u);
  EXPECT_EQ(n.rejected_length, 24u + 24u);  // random lengths and the short ones
  EXPECT_GE(n.rejected(), 24u * 3 - 1);     // zeros: bad mode; random 1206-byte ones are rare
  EXPECT_EQ(n.scans, clean_a.counters().scans);
}

TEST(Vlp16Assembler, PacketAcrossTheHourIsNotLate) {
  Vlp16ScanAssembler a;
  Collected c;
  feed(a, c, make_packet(vlp16::kMicrosPerHour - 700, 0, 40));
  feed(a, c, make_packet(627, 480, 40));  // 1327 us later, past the top of the hour
  EXPECT_EQ(a.counters().accepted, 2u);
  EXPECT_EQ(a.counters().out_of_order, 0u);
  EXPECT_EQ(a.counters().gaps, 0u);
}

TEST(Vlp16Assembler, AGapClosesTheScan) {
  Vlp16ScanAssembler a;
  Collected c;
  feed(a, c, make_packet(1000, 0, 40));
  feed(a, c, make_packet(2327, 480, 40));
  feed(a, c, make_packet(2327 + 300000, 960, 40));  // 0.3 s of packets lost: no wrap seen
  drain(a, c, true);
  EXPECT_EQ(a.counters().gaps, 1u);
  EXPECT_EQ(a.counters().scans, 1u);
  ASSERT_EQ(c.scans.size(), 2u);
  EXPECT_EQ(c.scans[0].size(), 2u * (384 - 12));
  EXPECT_EQ(c.scans[1].size(), 384u - 12);
}

TEST(Vlp16Assembler, FirstPacketOpensAScanWithoutEndingOne) {
  Vlp16ScanAssembler a;
  Collected c;
  feed(a, c, make_packet(1000, 35000, 40));  // starts late in a turn: no end for a scan never begun
  EXPECT_EQ(a.counters().scans, 0u);
  feed(a, c, make_packet(2327, 35480, 40));
  feed(a, c, make_packet(3654, 35960, 40));  // wraps after its first block
  EXPECT_EQ(a.counters().scans, 1u);
}

TEST(Vlp16Assembler, FullBufferWaitsForTake) {
  Vlp16ScanAssembler a;
  const Stream s;
  uint32_t i = 0;
  while (!a.ready()) {
    const Payload p = s.packet(i++);
    a.add(p.data(), p.size(), i);
  }
  EXPECT_EQ(i, Vlp16ScanAssembler::kChunkPackets);
  const Payload extra = s.packet(i);
  a.add(extra.data(), extra.size(), 99);  // the caller's bug: dropped, counted
  EXPECT_EQ(a.counters().not_taken, 1u);
  PointChunk ch;
  ASSERT_TRUE(a.take(ch, false));
  EXPECT_FALSE(ch.end_of_scan);
  EXPECT_EQ(ch.count, Vlp16ScanAssembler::kChunkPackets * (384u - 12));
  EXPECT_EQ(ch.stamp_us, Vlp16ScanAssembler::kChunkPackets);  // receive time of the last packet
  EXPECT_FALSE(a.take(ch, true));  // released, nothing held
}

TEST(Vlp16Assembler, InvertedMountMatchesTheSimulatorsFrame) {
  Vlp16ScanAssembler::Config cfg;
  cfg.mount = vlp16::Mount::kInverted;
  Vlp16ScanAssembler a(cfg);
  Collected c;
  feed(a, c, make_packet(1000, 9000, 40));
  drain(a, c, true);
  ASSERT_FALSE(c.scans[0].empty());
  const LidarPoint& p = c.scans[0].front();  // laser 0, sensor azimuth 90 deg
  EXPECT_EQ(p.azimuth_cdeg, 9000);           // counter-clockwise 90 deg in S: to the left
  EXPECT_GT(p.y, 0.0f);
  EXPECT_GT(p.z, 0.0f);  // laser 0 looks down in V: up in S
  EXPECT_EQ(p.ring, 15);
}

TEST(Vlp16Assembler, DualReturnStreamMakesScans) {
  Vlp16ScanAssembler a;
  Collected c;
  for (uint32_t i = 0; i < 200; ++i)
    feed(a, c, test::make_dual_packet(1000 + i * 1327, static_cast<uint16_t>(i * 6 * 80 % 36000), 80));
  drain(a, c, true);
  EXPECT_EQ(a.counters().accepted, 200u);
  EXPECT_EQ(a.counters().scans, 2u);  // 200 packets x 6 azimuths x 0.8 deg = 2.67 turns
}
