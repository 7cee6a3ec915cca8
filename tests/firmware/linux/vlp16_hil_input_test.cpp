// The hardware-in-loop agent gets the in-process run's lidar input: the simulator's slices, through the
// VLP-16 emitter (sim/hil/vlp16_emitter), UDP and the agent's source, come out as the same scans of the
// same points (to the packet format's 2 mm distance units) in the simulator's sensor frame S.
#include <gtest/gtest.h>

#include <poll.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <vector>

#include "firmware/linux/vlp16_udp_source.hpp"
#include "shared/sensor/vlp16_scan_assembler.hpp"
#include "sim/hil/vlp16_emitter.hpp"
#include "sim/simulation.hpp"

using namespace muitare;
using namespace muitare::sim;

namespace {

constexpr uint64_t kUnixBase = 1'765'000'000'000'000ull;  // some wall-clock time, in us

ScenarioConfig scenario() {
  ScenarioConfig cfg;
  cfg.world = "loop";
  cfg.robots = 1;
  cfg.lidar.horizontal_resolution_deg = 0.4;  // 900 columns, the hil default
  return cfg;
}

bool by_ray(const LidarPoint& a, const LidarPoint& b) {
  return a.azimuth_cdeg != b.azimuth_cdeg ? a.azimuth_cdeg < b.azimuth_cdeg : a.ring < b.ring;
}

// Scan k's points match: same rays, positions within the distance quantum.
void expect_same_scan(std::vector<LidarPoint> sim_points, std::vector<LidarPoint> got, size_t k) {
  std::sort(sim_points.begin(), sim_points.end(), by_ray);
  std::sort(got.begin(), got.end(), by_ray);
  ASSERT_EQ(got.size(), sim_points.size()) << "scan " << k;
  float worst = 0;
  for (size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].ring, sim_points[i].ring);
    ASSERT_EQ(got[i].azimuth_cdeg, sim_points[i].azimuth_cdeg);
    const float dx = got[i].x - sim_points[i].x, dy = got[i].y - sim_points[i].y, dz = got[i].z - sim_points[i].z;
    worst = std::max(worst, std::sqrt(dx * dx + dy * dy + dz * dz));
  }
  EXPECT_LT(worst, 0.0015f) << "scan " << k;  // 1 mm rounding of the distance, float trigonometry
}

}  // namespace

TEST(Vlp16HilInput, EmitterPacketsDecodeToTheSimulatorsScans) {
  Simulation sim(scenario());
  hil::Vlp16PacketStream stream(900);
  sensor::Vlp16ScanAssembler::Config cfg;
  cfg.mount = sensor::vlp16::Mount::kInverted;
  sensor::Vlp16ScanAssembler assembler(cfg);
  std::map<uint32_t, std::vector<LidarPoint>> sim_scans;
  std::vector<std::vector<LidarPoint>> got(1);
  std::vector<hil::Vlp16Bytes> packets;
  bool first = true;
  for (int step = 0; step < 35; ++step) {
    sim.set_velocity_command(0, 1.0, 0.3);
    sim.step();
    for (const LidarChunk& c : sim.take_lidar(0)) {
      auto& s = sim_scans[c.scan_index];
      s.insert(s.end(), c.points.begin(), c.points.end());
      packets.clear();
      stream.add(c, kUnixBase + c.stamp_us, packets);
      for (const auto& p : packets) {
        if (first) {  // the first packet is stamped with its first firing: column 0 at sim time 0
          sensor::vlp16::Packet d;
          ASSERT_EQ(sensor::vlp16::decode(p.data(), p.size(), d), Status::kOk);
          EXPECT_EQ(d.timestamp_us, kUnixBase % sensor::vlp16::kMicrosPerHour);
          EXPECT_EQ(d.blocks[0].azimuth_cdeg, 0);
          EXPECT_EQ(d.blocks[1].azimuth_cdeg, 80);  // two columns of 0.4 deg a block
          first = false;
        }
        assembler.add(p.data(), p.size(), c.stamp_us);
        sensor::PointChunk ch;
        while (assembler.take(ch, false)) {
          got.back().insert(got.back().end(), ch.points, ch.points + ch.count);
          if (ch.end_of_scan) got.emplace_back();
        }
      }
    }
  }
  EXPECT_EQ(stream.points_unmapped(), 0u);
  EXPECT_EQ(stream.discontinuities(), 0u);
  EXPECT_EQ(assembler.counters().rejected(), 0u);
  EXPECT_EQ(assembler.counters().scans, 3u);  // 3.5 turns: three scans ended by the wrap
  ASSERT_GE(got.size(), 4u);
  for (size_t k = 0; k < 3; ++k) {
    ASSERT_FALSE(sim_scans[k].empty());
    expect_same_scan(sim_scans[k], got[k], k);
  }
}

TEST(Vlp16HilInput, OverUdpIntoTheAgentsSource) {
  struct StepClock : firmware::Clock {
    TimeUs t = 0;
    TimeUs now_us() override { return t; }
  } clock;
  sensor::Vlp16ScanAssembler::Config cfg;
  cfg.mount = sensor::vlp16::Mount::kInverted;
  firmware::linux_agent::Vlp16UdpSource source(clock, cfg);
  ASSERT_EQ(source.open("127.0.0.1:0"), Status::kOk);
  hil::Vlp16Emitter emitter(source.bound_port(), 900);
  ASSERT_TRUE(emitter.ok()) << emitter.error();

  Simulation sim(scenario());
  std::map<uint32_t, size_t> sim_points;
  std::vector<size_t> got(1, 0);
  std::vector<TimeUs> scan_end_stamps;
  for (int step = 0; step < 25; ++step) {
    sim.step();
    clock.t = sim.sim_time_us();
    for (const LidarChunk& c : sim.take_lidar(0)) {
      sim_points[c.scan_index] += c.points.size();
      emitter.emit(c, kUnixBase + c.stamp_us);
    }
    pollfd p{source.poll_fd(), POLLIN, 0};
    (void)::poll(&p, 1, 20);  // loopback delivers at once; the wait is a bound
    firmware::ScanChunk ch;
    while (source.next_chunk(ch)) {
      got.back() += ch.count;
      if (ch.end_of_scan) {
        got.push_back(0);
        scan_end_stamps.push_back(ch.stamp_us);
      }
    }
  }
  EXPECT_EQ(emitter.send_errors(), 0u);
  EXPECT_EQ(emitter.packets_sent(), source.socket_counters().datagrams);
  EXPECT_EQ(source.counters().rejected(), 0u);
  ASSERT_EQ(scan_end_stamps.size(), 2u);
  EXPECT_EQ(got[0], sim_points[0]);
  EXPECT_EQ(got[1], sim_points[1]);
  // A scan ends with the first packet of the next turn: within the step after the sim's last column.
  EXPECT_EQ(scan_end_stamps[0], 110'000u);
  EXPECT_EQ(scan_end_stamps[1], 210'000u);
}

TEST(Vlp16HilInput, EmitterRefusesTooFewColumnsAndCountsGaps) {
  EXPECT_THROW(hil::Vlp16PacketStream(71), std::invalid_argument);
  EXPECT_NO_THROW(hil::Vlp16PacketStream(90));
  hil::Vlp16PacketStream stream(900);
  std::vector<hil::Vlp16Bytes> out;
  LidarChunk c;
  c.first_column = 0;
  c.end_column = 90;
  c.stamp_us = 10'000;
  stream.add(c, kUnixBase + c.stamp_us, out);
  EXPECT_EQ(out.size(), 3u);  // 90 firings: 3 packets, 18 firings wait
  c.first_column = 180;       // a slice skipped
  c.end_column = 270;
  c.stamp_us = 30'000;
  out.clear();
  stream.add(c, kUnixBase + c.stamp_us, out);
  EXPECT_EQ(stream.discontinuities(), 1u);
  EXPECT_EQ(out.size(), 3u);  // the 18 waiting firings were dropped, not mixed in
  LidarPoint odd;
  odd.ring = 16;
  odd.x = 1;
  c.points = {odd};
  c.first_column = 270;
  c.end_column = 360;
  stream.add(c, kUnixBase + 40'000, out);
  EXPECT_EQ(stream.points_unmapped(), 1u);
}

TEST(Vlp16HilInput, JitteryWallClockNeverMakesALatePacket) {
  // The real-time loop reads CLOCK_REALTIME once per step; it wakes up to a few ms late. Stamps derived
  // from those readings must still increase, or the agent drops packets as late.
  hil::Vlp16PacketStream stream(900);
  sensor::Vlp16ScanAssembler assembler;
  std::vector<hil::Vlp16Bytes> out;
  for (uint32_t step = 0; step < 60; ++step) {
    LidarChunk c;
    c.scan_index = step / 10;
    c.first_column = static_cast<uint16_t>(step % 10 * 90);
    c.end_column = static_cast<uint16_t>(c.first_column + 90);
    c.stamp_us = (step + 1) * 10'000ull;
    const uint64_t late_by = step % 3 == 1 ? 4'000 : 0;  // every third step read 4 ms late
    out.clear();
    stream.add(c, kUnixBase + c.stamp_us + late_by, out);
    for (const auto& p : out) {
      assembler.add(p.data(), p.size(), c.stamp_us);
      sensor::PointChunk ch;
      while (assembler.take(ch, false)) {
      }
    }
  }
  EXPECT_GT(stream.clamped_times(), 0u);
  EXPECT_EQ(assembler.counters().out_of_order, 0u);
  EXPECT_EQ(assembler.counters().duplicates, 0u);
  EXPECT_EQ(assembler.counters().accepted, stream.packets());
  EXPECT_EQ(assembler.counters().scans, 5u);
}
