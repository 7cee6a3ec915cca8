// The simulator's lidar as a Velodyne VLP-16 on the network: each robot's lidar slices become VLP-16
// data packets (shared/sensor/vlp16.hpp) sent over UDP to 127.0.0.1:port, in time order, stamped with
// the real time of their first firing (microseconds past the hour, as the sensor's clock).
//
// The simulated lidar turns counter-clockwise seen from above (azimuth counter-clockwise from x, ring 0
// lowest), which is a VLP-16 mounted upside down (vlp16::Mount::kInverted): the packets are what such a
// sensor sends, and the agent decodes them with the same mount back into the simulator's sensor frame S.
// One simulated column is one firing (16 lasers), two firings a block, 24 a packet; at the default
// 900 columns (0.4 deg) and 10 Hz that is 375 packets/s. A real VLP-16 fires every 55.296 us (0.2 deg
// at 10 Hz); here the firing period is 1 / (hz x columns), the packet format is the same.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "shared/sensor/vlp16.hpp"
#include "sim/simulation.hpp"

namespace muitare::sim::hil {

using Vlp16Bytes = std::array<uint8_t, sensor::vlp16::kPacketBytes>;

// Pure part: slices in, complete packets out (the firings of an unfinished packet wait for the next
// slice, as the sensor's own buffering does).
class Vlp16PacketStream {
 public:
  // columns: per revolution (the simulator's 360 / horizontal_resolution_deg), at least 90 so a block
  // step stays under the decoder's limit; throws std::invalid_argument otherwise.
  explicit Vlp16PacketStream(int columns, double rotation_hz = 10.0);

  // Appends the packets the slice completes to `out`. t_unix_us: CLOCK_REALTIME of chunk.stamp_us.
  void add(const LidarChunk& chunk, uint64_t t_unix_us, std::vector<Vlp16Bytes>& out);

  uint64_t packets() const { return packets_; }
  uint64_t points_encoded() const { return points_encoded_; }
  uint64_t points_unmapped() const { return points_unmapped_; }  // ring/azimuth not a column (counted, dropped)
  uint64_t discontinuities() const { return discontinuities_; }  // a slice not following the last one
  uint64_t clamped_times() const { return clamped_times_; }  // firings stamped later than the caller's clock said

 private:
  void add_firing(uint16_t azimuth_cdeg, const uint16_t* distance, uint64_t t_unix_us, std::vector<Vlp16Bytes>& out);

  int columns_;
  double rotation_hz_;
  sensor::vlp16::Packet packet_;
  size_t firing_ = 0;  // firings already in packet_
  bool have_last_ = false;
  uint64_t last_column_ = 0;  // scan_index * columns + column of the last firing
  bool have_time_ = false;
  uint64_t last_time_us_ = 0;  // CLOCK_REALTIME of the last firing: stamps never go backwards
  std::vector<uint16_t> distances_;  // scratch: [column of the slice][laser]
  uint64_t packets_ = 0, points_encoded_ = 0, points_unmapped_ = 0, discontinuities_ = 0, clamped_times_ = 0;
};

// A UDP socket that sends datagrams to one IPv4 address and port, non-blocking (a full send buffer
// is a counted error, never a stall of the real-time loop).
class UdpSender {
 public:
  UdpSender(const char* ipv4, uint16_t port);
  ~UdpSender();
  UdpSender(const UdpSender&) = delete;
  UdpSender& operator=(const UdpSender&) = delete;

  bool ok() const { return fd_ >= 0; }
  const char* error() const { return error_.c_str(); }
  bool send(const uint8_t* data, size_t size);
  uint64_t sent() const { return sent_; }
  uint64_t errors() const { return errors_; }

 private:
  int fd_ = -1;
  std::string error_;
  unsigned char address_[16] = {};  // sockaddr_in
  uint64_t sent_ = 0, errors_ = 0;
};

// One robot's VLP-16: the packet stream and its sender to 127.0.0.1:udp_port.
class Vlp16Emitter {
 public:
  Vlp16Emitter(uint16_t udp_port, int columns, double rotation_hz = 10.0);

  bool ok() const { return sender_.ok(); }
  const char* error() const { return sender_.error(); }
  // The slice the lidar swept in one step; t_unix_us = CLOCK_REALTIME of chunk.stamp_us.
  void emit(const LidarChunk& chunk, uint64_t t_unix_us);
  uint64_t packets_sent() const { return sender_.sent(); }
  uint64_t send_errors() const { return sender_.errors(); }
  const Vlp16PacketStream& stream() const { return stream_; }

 private:
  Vlp16PacketStream stream_;
  UdpSender sender_;
  std::vector<Vlp16Bytes> packets_;
};

}  // namespace muitare::sim::hil
