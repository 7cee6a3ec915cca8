// Turns a stream of VLP-16 data packets (as datagrams arrive: possibly malformed, duplicated, late or
// missing) into chunks of sensor-frame points and scan ends, the form the agent core takes
// (Agent::on_scan_chunk / on_end_of_scan). Transport-free: the Linux agent feeds it UDP datagrams, an
// MCU could feed it Ethernet frames. Static buffers; time is an argument.
//
// Rules, per packet:
//   - a packet the decoder refuses is dropped and counted by reason;
//   - order comes from the sensor's timestamp (microseconds past the hour, wrapping at the hour): the
//     same timestamp as the last accepted packet is a duplicate, an older one is late (out of order);
//     both are dropped and counted (a late packet's points belong to a scan already handed out);
//   - a scan ends where the sensor azimuth wraps (a firing's azimuth below the previous firing's),
//     which may be inside a packet: the firings before the wrap close the scan, the rest open the next;
//   - a gap of more than kMaxGapUs in the timestamps (lost packets, a sensor restart) also closes the
//     open scan, so a scan never mixes two revolutions.
#pragma once

#include <cstddef>
#include <cstdint>

#include "shared/core/geometry.hpp"
#include "shared/sensor/vlp16.hpp"

namespace muitare::sensor {

struct Vlp16Counters {
  uint32_t packets = 0;         // offered to add()
  uint32_t accepted = 0;
  uint32_t rejected_length = 0;  // by decoder reason (vlp16::Reject)
  uint32_t rejected_flag = 0;
  uint32_t rejected_azimuth = 0;
  uint32_t rejected_azimuth_step = 0;
  uint32_t rejected_factory = 0;  // return mode or product id
  uint32_t rejected_timestamp = 0;
  uint32_t duplicates = 0;
  uint32_t out_of_order = 0;
  uint32_t not_taken = 0;  // add() while a chunk waited for take(): the caller's bug, the packet is dropped
  uint32_t gaps = 0;       // scans closed by a timestamp gap
  uint32_t scans = 0;      // scan ends handed out (by wrap or gap)
  uint32_t chunks = 0;
  uint32_t points = 0;     // returns handed out
  uint32_t no_returns = 0; // channels with distance 0

  uint32_t rejected() const {
    return rejected_length + rejected_flag + rejected_azimuth + rejected_azimuth_step + rejected_factory +
           rejected_timestamp;
  }
};

// A chunk of one scan: points in S, valid until the next add() or take().
struct PointChunk {
  const LidarPoint* points = nullptr;
  size_t count = 0;
  TimeUs stamp_us = 0;       // receive time of the chunk's last packet (the caller's clock)
  bool end_of_scan = false;  // this chunk completes a scan
};

class Vlp16ScanAssembler {
 public:
  static constexpr size_t kChunkPackets = 8;  // about 10 ms of a real VLP-16 (754 packets/s)
  static constexpr size_t kChunkPoints = kChunkPackets * vlp16::kMaxPointsPerPacket;
  static constexpr uint32_t kMaxGapUs = 250'000;  // longer than a revolution at 5 Hz, the slowest rate

  struct Config {
    vlp16::Mount mount = vlp16::Mount::kUpright;
    bool strongest_of_dual = false;  // dual return mode: take the strongest return instead of the last
  };

  Vlp16ScanAssembler() = default;
  explicit Vlp16ScanAssembler(const Config& config) : config_(config) {}

  // One datagram received at `now`. Call only while ready() is false (a full chunk or a scan end waits
  // for take() otherwise; such a packet is dropped and counted as not_taken).
  void add(const uint8_t* data, size_t size, TimeUs now);
  // A chunk is waiting: the buffer cannot take another packet, or a scan ended.
  bool ready() const { return !handed_ && (end_pending_ || count_ + vlp16::kMaxPointsPerPacket > kChunkPoints); }
  // Hands out the waiting chunk; with `flush`, also a partial one (any points held). False: nothing.
  bool take(PointChunk& out, bool flush);

  const Vlp16Counters& counters() const { return counters_; }
  const Config& config() const { return config_; }

 private:
  void release();  // drops the chunk handed out last; the points after a wrap move to the front
  void append_firings(const vlp16::Firing* f, size_t n, LidarPoint* dst, size_t& count);

  Config config_;
  Vlp16Counters counters_;
  LidarPoint points_[kChunkPoints];
  size_t count_ = 0;
  LidarPoint carry_[vlp16::kMaxPointsPerPacket];  // firings after a wrap, for the next scan
  size_t carry_count_ = 0;
  bool end_pending_ = false;  // points_ holds the end of a scan
  bool handed_ = false;       // points_ was handed out by take() and is released at the next call
  bool have_last_ = false;
  uint32_t last_stamp_ = 0;   // sensor timestamp of the last accepted packet
  uint16_t last_azimuth_ = 0; // sensor azimuth of its last firing
  TimeUs rx_stamp_ = 0;
  vlp16::Packet packet_;      // decode scratch (5 kB: not on the stack)
};

}  // namespace muitare::sensor
