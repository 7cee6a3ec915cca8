#include "shared/sensor/vlp16_scan_assembler.hpp"

namespace muitare::sensor {

using namespace vlp16;

void Vlp16ScanAssembler::release() {
  if (!handed_) return;
  handed_ = false;
  if (end_pending_) {
    for (size_t i = 0; i < carry_count_; ++i) points_[i] = carry_[i];
    count_ = carry_count_;
    carry_count_ = 0;
    end_pending_ = false;
  } else {
    count_ = 0;
  }
}

void Vlp16ScanAssembler::append_firings(const Firing* f, size_t n, LidarPoint* dst, size_t& count) {
  LidarPoint one[kLasers];
  for (size_t i = 0; i < n; ++i) {
    const size_t m = firing_points(f[i], config_.mount, one);
    for (size_t j = 0; j < m; ++j) dst[count++] = one[j];
    counters_.no_returns += static_cast<uint32_t>(kLasers - m);
  }
}

void Vlp16ScanAssembler::add(const uint8_t* data, size_t size, TimeUs now) {
  release();
  ++counters_.packets;
  if (ready()) {
    ++counters_.not_taken;
    return;
  }
  Reject why = Reject::kNone;
  if (decode(data, size, packet_, &why) != Status::kOk) {
    switch (why) {
      case Reject::kLength: ++counters_.rejected_length; break;
      case Reject::kFlag: ++counters_.rejected_flag; break;
      case Reject::kAzimuth: ++counters_.rejected_azimuth; break;
      case Reject::kAzimuthStep: ++counters_.rejected_azimuth_step; break;
      case Reject::kReturnMode:
      case Reject::kProduct: ++counters_.rejected_factory; break;
      case Reject::kTimestamp:
      case Reject::kNone: ++counters_.rejected_timestamp; break;
    }
    return;
  }
  const uint32_t stamp = packet_.timestamp_us;
  bool gap = false;
  if (have_last_) {
    const uint32_t dt = (stamp + kMicrosPerHour - last_stamp_) % kMicrosPerHour;  // forward, over the hour
    if (dt == 0) {
      ++counters_.duplicates;
      return;
    }
    if (dt > kMicrosPerHour / 2) {
      ++counters_.out_of_order;
      return;
    }
    gap = dt > kMaxGapUs;
  }
  ++counters_.accepted;
  Firing f[kMaxFiringsPerPacket];
  const size_t n = firings(packet_, f, config_.strongest_of_dual);
  // First firing of the next scan: at the wrap of the azimuth (the head spins towards larger azimuths).
  size_t next = n;
  if (have_last_ && (gap || f[0].azimuth_cdeg < last_azimuth_)) {
    next = 0;
  } else {
    for (size_t i = 1; i < n; ++i)
      if (f[i].azimuth_cdeg < f[i - 1].azimuth_cdeg) {
        next = i;
        break;
      }
  }
  append_firings(f, next, points_, count_);
  if (next < n) {
    carry_count_ = 0;
    append_firings(f + next, n - next, carry_, carry_count_);
    end_pending_ = true;
    if (gap) ++counters_.gaps;
  }
  have_last_ = true;
  last_stamp_ = stamp;
  last_azimuth_ = f[n - 1].azimuth_cdeg;
  rx_stamp_ = now;
}

bool Vlp16ScanAssembler::take(PointChunk& out, bool flush) {
  release();
  if (!ready() && !(flush && count_ > 0)) return false;
  out.points = points_;
  out.count = count_;
  out.stamp_us = rx_stamp_;
  out.end_of_scan = end_pending_;
  handed_ = true;
  ++counters_.chunks;
  counters_.points += static_cast<uint32_t>(count_);
  if (end_pending_) ++counters_.scans;
  return true;
}

}  // namespace muitare::sensor
