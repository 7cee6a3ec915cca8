// The VLP-16 codec against hand-built payloads: byte offsets, interpolation, both mounts, hostile input.
#include "shared/sensor/vlp16.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "tests/shared/sensor/vlp16_test_packets.hpp"

using namespace muitare;
using namespace muitare::sensor;
using namespace muitare::sensor::vlp16;
using test::make_dual_packet;
using test::make_packet;
using test::Payload;

namespace {

Reject decode_reason(const Payload& b) {
  Packet p;
  Reject why = Reject::kNone;
  const Status s = decode(b.data(), b.size(), p, &why);
  EXPECT_EQ(s == Status::kOk, why == Reject::kNone);
  return why;
}

constexpr float kDeg = 3.14159265358979323846f / 180.0f;

}  // namespace

TEST(Vlp16Codec, EncodeWritesTheManualsOffsets) {
  Packet p;
  for (size_t k = 0; k < kBlocks; ++k) {
    p.blocks[k].azimuth_cdeg = static_cast<uint16_t>(0x1234 + k);
    p.blocks[k].distance[0][0] = static_cast<uint16_t>(0xA0B0 + k);
    p.blocks[k].reflectivity[0][0] = 0x11;
    p.blocks[k].distance[1][15] = 0x0C0D;
    p.blocks[k].reflectivity[1][15] = 0x22;
  }
  p.timestamp_us = 0x01020304;
  p.mode = ReturnMode::kLast;
  uint8_t b[kPacketBytes + 10];
  std::memset(b, 0x5A, sizeof b);
  ASSERT_EQ(encode(p, b, sizeof b), Status::kOk);
  for (size_t k = 0; k < kBlocks; ++k) {
    const size_t o = k * 100;
    EXPECT_EQ(b[o], 0xFF);
    EXPECT_EQ(b[o + 1], 0xEE);
    EXPECT_EQ(b[o + 2], 0x34 + k);  // azimuth little endian
    EXPECT_EQ(b[o + 3], 0x12);
    EXPECT_EQ(b[o + 4], 0xB0 + k);  // channel 0: distance LE, reflectivity
    EXPECT_EQ(b[o + 5], 0xA0);
    EXPECT_EQ(b[o + 6], 0x11);
    EXPECT_EQ(b[o + 4 + 31 * 3], 0x0D);  // channel 31 = firing 2, laser 15
    EXPECT_EQ(b[o + 5 + 31 * 3], 0x0C);
    EXPECT_EQ(b[o + 6 + 31 * 3], 0x22);
  }
  EXPECT_EQ(b[1200], 0x04);
  EXPECT_EQ(b[1201], 0x03);
  EXPECT_EQ(b[1202], 0x02);
  EXPECT_EQ(b[1203], 0x01);
  EXPECT_EQ(b[1204], 0x38);
  EXPECT_EQ(b[1205], 0x22);
  EXPECT_EQ(b[1206], 0x5A);  // nothing written past the payload
}

TEST(Vlp16Codec, DecodesHandBuiltBytes) {
  const Payload b = make_packet(123456, 35900, 40, 0x37, 3);
  Packet p;
  ASSERT_EQ(decode(b.data(), b.size(), p), Status::kOk);
  EXPECT_EQ(p.timestamp_us, 123456u);
  EXPECT_EQ(p.mode, ReturnMode::kStrongest);
  EXPECT_EQ(p.blocks[0].azimuth_cdeg, 35900);
  EXPECT_EQ(p.blocks[3].azimuth_cdeg, 20);  // wrapped
  for (size_t k = 0; k < kBlocks; ++k)
    for (size_t f = 0; f < 2; ++f)
      for (size_t l = 0; l < kLasers; ++l) {
        EXPECT_EQ(p.blocks[k].distance[f][l], test::test_distance(3, k, f, l));
        EXPECT_EQ(p.blocks[k].reflectivity[f][l], l + 16 * f);
      }
}

TEST(Vlp16Codec, RoundTripIsByteExact) {
  const Payload b = make_packet(3599999999u, 100, 80);
  Packet p;
  ASSERT_EQ(decode(b.data(), b.size(), p), Status::kOk);
  uint8_t again[kPacketBytes];
  ASSERT_EQ(encode(p, again, sizeof again), Status::kOk);
  EXPECT_EQ(std::memcmp(again, b.data(), kPacketBytes), 0);
}

TEST(Vlp16Codec, SecondFiringIsInterpolatedHalfWayToTheNextBlock) {
  Packet p;
  ASSERT_EQ(decode(make_packet(0, 35880, 40).data(), kPacketBytes, p), Status::kOk);
  Firing f[kMaxFiringsPerPacket];
  ASSERT_EQ(firings(p, f), 24u);
  EXPECT_EQ(f[0].azimuth_cdeg, 35880);
  EXPECT_EQ(f[1].azimuth_cdeg, 35900);
  EXPECT_EQ(f[5].azimuth_cdeg, 35980);  // block 2 at 35960 + 20
  EXPECT_EQ(f[6].azimuth_cdeg, 0);      // block 3 at the wrap
  EXPECT_EQ(f[7].azimuth_cdeg, 20);
  EXPECT_EQ(f[23].azimuth_cdeg, (35880 + 11 * 40 + 20) % 36000);  // last block: the previous step
  EXPECT_EQ(f[1].distance, p.blocks[0].distance[1]);
  // A block pair straddling the wrap: 35990 -> 30 is a step of 40, the firing between is at 10.
  Packet q;
  ASSERT_EQ(decode(make_packet(0, 35590, 400).data(), kPacketBytes, q), Status::kOk);
  ASSERT_EQ(firings(q, f), 24u);
  EXPECT_EQ(q.blocks[1].azimuth_cdeg, 35990);
  EXPECT_EQ(f[3].azimuth_cdeg, 190);  // half of 400 past 35990
}

TEST(Vlp16Codec, DualReturnGivesTwelveFiringsOfOneReturn) {
  const Payload b = make_dual_packet(10, 1000, 80);
  Packet p;
  ASSERT_EQ(decode(b.data(), b.size(), p), Status::kOk);
  EXPECT_EQ(p.mode, ReturnMode::kDual);
  Firing last[kMaxFiringsPerPacket], strongest[kMaxFiringsPerPacket];
  ASSERT_EQ(firings(p, last, false), 12u);
  ASSERT_EQ(firings(p, strongest, true), 12u);
  EXPECT_EQ(last[0].azimuth_cdeg, 1000);
  EXPECT_EQ(last[1].azimuth_cdeg, 1040);
  EXPECT_EQ(last[2].azimuth_cdeg, 1080);  // second pair
  EXPECT_EQ(last[11].azimuth_cdeg, 1000 + 5 * 80 + 40);
  EXPECT_EQ(last[2].distance[0], test::test_distance(0, 2, 0, 0));       // even block: last return
  EXPECT_EQ(strongest[2].distance[0], test::test_distance(0, 3, 0, 0));  // odd block: strongest
}

TEST(Vlp16Codec, PointsUprightFollowTheSensorsClockwiseAzimuth) {
  // Laser 0 looks 15 deg down; at sensor azimuth 0 straight ahead, at 90 deg (clockwise) to the right.
  const LidarPoint a = to_point(0, 0, 5000, Mount::kUpright);
  EXPECT_NEAR(a.x, 10.0f * std::cos(15 * kDeg), 1e-4);
  EXPECT_NEAR(a.y, 0.0f, 1e-4);
  EXPECT_NEAR(a.z, -10.0f * std::sin(15 * kDeg), 1e-4);
  EXPECT_EQ(a.ring, 0);
  EXPECT_EQ(a.azimuth_cdeg, 0);
  const LidarPoint b = to_point(15, 9000, 500, Mount::kUpright);  // laser 15: 15 deg up, 1 m
  EXPECT_NEAR(b.x, 0.0f, 1e-4);
  EXPECT_NEAR(b.y, -std::cos(15 * kDeg), 1e-4);
  EXPECT_NEAR(b.z, std::sin(15 * kDeg), 1e-4);
  EXPECT_EQ(b.ring, 15);
  EXPECT_EQ(b.azimuth_cdeg, 27000);  // counter-clockwise in S
}

TEST(Vlp16Codec, PointsInvertedAreTheHalfTurnAboutX) {
  const LidarPoint a = to_point(0, 9000, 500, Mount::kInverted);  // looks 15 deg down in V = up in S
  EXPECT_NEAR(a.x, 0.0f, 1e-4);
  EXPECT_NEAR(a.y, std::cos(15 * kDeg), 1e-4);
  EXPECT_NEAR(a.z, std::sin(15 * kDeg), 1e-4);
  EXPECT_EQ(a.ring, 15);
  EXPECT_EQ(a.azimuth_cdeg, 9000);
  for (uint8_t laser = 0; laser < kLasers; ++laser)
    for (uint16_t az : {0, 1234, 17999, 35999}) {
      const LidarPoint u = to_point(laser, az, 1000, Mount::kUpright);
      const LidarPoint i = to_point(laser, az, 1000, Mount::kInverted);
      EXPECT_NEAR(i.x, u.x, 1e-5);
      EXPECT_NEAR(i.y, -u.y, 1e-5);
      EXPECT_NEAR(i.z, -u.z, 1e-5);
    }
}

TEST(Vlp16Codec, RingAndAzimuthOfSAreInvertible) {
  for (Mount m : {Mount::kUpright, Mount::kInverted})
    for (uint8_t ring = 0; ring < kLasers; ++ring)
      for (uint16_t az_s : {0, 40, 9000, 18000, 35960}) {
        const uint8_t laser = laser_of_ring(ring, m);
        ASSERT_LT(laser, kLasers);
        const LidarPoint p = to_point(laser, sensor_azimuth_of(az_s, m), 2500, m);
        EXPECT_EQ(p.ring, ring);
        EXPECT_EQ(p.azimuth_cdeg, az_s);
        const float el = std::atan2(p.z, std::hypot(p.x, p.y)) / kDeg;
        EXPECT_NEAR(el, -15.0f + 2.0f * ring, 1e-3);  // ring 0 lowest, 2 deg apart, in S
        const float az = std::atan2(p.y, p.x) / kDeg;
        EXPECT_NEAR(std::remainder(az - az_s / 100.0f, 360.0f), 0.0f, 1e-3);
      }
}

TEST(Vlp16Codec, NoReturnGivesNoPoint) {
  Packet p;
  ASSERT_EQ(decode(make_packet(0, 0, 40).data(), kPacketBytes, p), Status::kOk);
  Firing f[kMaxFiringsPerPacket];
  firings(p, f);
  LidarPoint pts[kLasers];
  EXPECT_EQ(firing_points(f[0], Mount::kUpright, pts), 16u);
  EXPECT_EQ(firing_points(f[1], Mount::kUpright, pts), 15u);  // laser 5 of firing 2 is 0
  for (size_t i = 0; i < 15; ++i) EXPECT_NE(pts[i].ring, 10);  // laser 5 looks 5 deg up: ring 10
}

TEST(Vlp16Codec, DistanceUnits) {
  EXPECT_EQ(distance_units(10.0f), 5000);
  EXPECT_EQ(distance_units(0.0011f), 1);
  EXPECT_EQ(distance_units(131.07f), 65535);
  EXPECT_EQ(distance_units(131.08f), 0);
  EXPECT_EQ(distance_units(-1.0f), 0);
  EXPECT_EQ(distance_units(std::nanf("")), 0);
  EXPECT_EQ(distance_units(INFINITY), 0);
}

TEST(Vlp16Codec, EncodeRefusesOutOfRangeFields) {
  uint8_t b[kPacketBytes];
  Packet p;
  EXPECT_EQ(encode(p, b, kPacketBytes - 1), Status::kInvalidArgument);
  EXPECT_EQ(encode(p, nullptr, kPacketBytes), Status::kInvalidArgument);
  p.blocks[4].azimuth_cdeg = 36000;
  EXPECT_EQ(encode(p, b, sizeof b), Status::kInvalidArgument);
  p.blocks[4].azimuth_cdeg = 0;
  p.timestamp_us = kMicrosPerHour;
  EXPECT_EQ(encode(p, b, sizeof b), Status::kInvalidArgument);
  p.timestamp_us = 0;
  p.mode = static_cast<ReturnMode>(0x40);
  EXPECT_EQ(encode(p, b, sizeof b), Status::kInvalidArgument);
}

TEST(Vlp16Hostile, WrongLengths) {
  const Payload good = make_packet(0, 0, 40);
  for (size_t n : {0, 1, 100, 1205, 1207, 1248, 2000}) {
    Payload b(n, 0);
    if (n > 0) std::memcpy(b.data(), good.data(), std::min(n, good.size()));
    EXPECT_EQ(decode_reason(b), Reject::kLength) << n;
  }
  Packet p;
  EXPECT_EQ(decode(nullptr, kPacketBytes, p), Status::kMalformed);
}

TEST(Vlp16Hostile, FieldsOutOfRange) {
  Payload b = make_packet(0, 0, 40);
  b[7 * 100 + 1] = 0xDD;  // block 7's flag
  EXPECT_EQ(decode_reason(b), Reject::kFlag);
  b = make_packet(0, 0, 40);
  test::put16(b, 3 * 100 + 2, 65535);
  EXPECT_EQ(decode_reason(b), Reject::kAzimuth);
  test::put16(b, 3 * 100 + 2, 36000);
  EXPECT_EQ(decode_reason(b), Reject::kAzimuth);
  EXPECT_EQ(decode_reason(make_packet(0, 0, 1001)), Reject::kAzimuthStep);  // more than 10 deg a block
  EXPECT_EQ(decode_reason(make_packet(0, 0, 1000)), Reject::kNone);
  EXPECT_EQ(decode_reason(make_packet(0, 0, 0)), Reject::kNone);  // a stopped head
  b = make_packet(0, 1000, 40);
  test::put16(b, 6 * 100 + 2, 900);  // backwards
  EXPECT_EQ(decode_reason(b), Reject::kAzimuthStep);
  b = make_dual_packet(0, 1000, 40);
  test::put16(b, 5 * 100 + 2, 1100);  // a dual pair with two azimuths
  EXPECT_EQ(decode_reason(b), Reject::kAzimuthStep);
  b = make_packet(0, 0, 40);
  b[1204] = 0x00;
  EXPECT_EQ(decode_reason(b), Reject::kReturnMode);
  b[1204] = 0x37;
  b[1205] = 0x21;  // an HDL-32E: other elevations
  EXPECT_EQ(decode_reason(b), Reject::kProduct);
  EXPECT_EQ(decode_reason(make_packet(kMicrosPerHour, 0, 40)), Reject::kTimestamp);
  EXPECT_EQ(decode_reason(make_packet(0xFFFFFFFFu, 0, 40)), Reject::kTimestamp);
  EXPECT_NE(decode_reason(Payload(kPacketBytes, 0)), Reject::kNone);     // all zero
  EXPECT_NE(decode_reason(Payload(kPacketBytes, 0xFF)), Reject::kNone);  // all ones
}

TEST(Vlp16Hostile, RandomAndMutatedBytesNeverCrashAndReencodeExactly) {
  std::mt19937 rng(8);
  const Payload good = make_packet(77, 500, 40);
  int accepted = 0;
  for (int i = 0; i < 20000; ++i) {
    Payload b;
    if (i % 2 == 0) {
      b.resize(i % 10 == 0 ? rng() % 1500 : kPacketBytes);
      for (auto& x : b) x = static_cast<uint8_t>(rng());
    } else {
      b = good;
      for (int m = 0, n = 1 + static_cast<int>(rng() % 4); m < n; ++m) b[rng() % b.size()] = static_cast<uint8_t>(rng());
    }
    Packet p;
    if (decode(b.data(), b.size(), p) != Status::kOk) continue;
    ++accepted;
    uint8_t again[kPacketBytes];
    ASSERT_EQ(encode(p, again, sizeof again), Status::kOk);
    ASSERT_EQ(std::memcmp(again, b.data(), kPacketBytes), 0);
    Firing f[kMaxFiringsPerPacket];
    const size_t n = firings(p, f);
    ASSERT_TRUE(n == 12 || n == 24);
    for (size_t k = 0; k < n; ++k) ASSERT_LT(f[k].azimuth_cdeg, kAzimuthFull);
  }
  EXPECT_GT(accepted, 1000);  // mutations of the distances still decode
}
