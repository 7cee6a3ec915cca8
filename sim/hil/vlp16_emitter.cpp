#include "sim/hil/vlp16_emitter.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace muitare::sim::hil {

namespace v = sensor::vlp16;

namespace {
constexpr uint8_t kReflectivity = 50;  // the simulator has no intensity; a mid value (0..100 diffuse)
}

Vlp16PacketStream::Vlp16PacketStream(int columns, double rotation_hz) : columns_(columns), rotation_hz_(rotation_hz) {
  // Two columns a block must step at most kMaxBlockStepCdeg: columns >= 2 * 36000 / 1000 = 72.
  if (columns < 72 || columns > 36000 || !(rotation_hz > 0.0))
    throw std::invalid_argument("vlp16 emitter: columns must be 72..36000 and the rotation rate positive");
}

void Vlp16PacketStream::add_firing(uint16_t azimuth_cdeg, const uint16_t* distance, uint64_t t_unix_us,
                                   std::vector<Vlp16Bytes>& out) {
  v::Block& b = packet_.blocks[firing_ / v::kFiringsPerBlock];
  const size_t f = firing_ % v::kFiringsPerBlock;
  if (f == 0) b.azimuth_cdeg = azimuth_cdeg;
  if (firing_ == 0) packet_.timestamp_us = static_cast<uint32_t>(t_unix_us % v::kMicrosPerHour);
  for (size_t l = 0; l < v::kLasers; ++l) {
    b.distance[f][l] = distance[l];
    b.reflectivity[f][l] = distance[l] != 0 ? kReflectivity : 0;
  }
  if (++firing_ < v::kMaxFiringsPerPacket) return;
  firing_ = 0;
  Vlp16Bytes bytes;
  if (v::encode(packet_, bytes.data(), bytes.size()) == Status::kOk) {
    out.push_back(bytes);
    ++packets_;
  }
}

void Vlp16PacketStream::add(const LidarChunk& chunk, uint64_t t_unix_us, std::vector<Vlp16Bytes>& out) {
  if (chunk.end_column <= chunk.first_column || chunk.end_column > columns_) return;
  const size_t n = chunk.end_column - chunk.first_column;
  distances_.assign(n * v::kLasers, 0);
  for (const LidarPoint& p : chunk.points) {
    // The simulator's column azimuths are floor(c * 36000 / columns): rounding recovers c.
    const long c = std::lround(static_cast<double>(p.azimuth_cdeg) * columns_ / 36000.0) % columns_;
    if (p.ring >= v::kLasers || c < chunk.first_column || c >= chunk.end_column) {
      ++points_unmapped_;
      continue;
    }
    const float range = std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
    const uint16_t d = v::distance_units(range);
    if (d == 0) {
      ++points_unmapped_;
      continue;
    }
    distances_[static_cast<size_t>(c - chunk.first_column) * v::kLasers + v::laser_of_ring(p.ring, v::Mount::kInverted)] = d;
    ++points_encoded_;
  }
  const uint64_t first = static_cast<uint64_t>(chunk.scan_index) * columns_ + chunk.first_column;
  if (have_last_ && first != last_column_ + 1) {
    // Columns missing (or repeated): a packet must hold consecutive firings, so the unfinished one goes.
    ++discontinuities_;
    firing_ = 0;
  }
  const double us_per_column = 1e6 / (rotation_hz_ * columns_);
  for (size_t i = 0; i < n; ++i) {
    const uint64_t column = first + i;
    // Real time of this column's firing: the chunk is stamped at the end of its step (sim time
    // chunk.stamp_us), the column fired at column * us_per_column of sim time.
    const double sim_us = static_cast<double>(column) * us_per_column;
    const double t = static_cast<double>(t_unix_us) - (static_cast<double>(chunk.stamp_us) - sim_us);
    // The caller's clock reading jitters from step to step (the real-time loop wakes late or early): a
    // firing is never stamped before the previous one, or the receiver would take its packet for a late one.
    uint64_t t_us = t > 0 ? static_cast<uint64_t>(t) : 0;
    if (have_time_ && t_us <= last_time_us_) {
      t_us = last_time_us_ + 1;
      ++clamped_times_;
    }
    have_time_ = true;
    last_time_us_ = t_us;
    const int c = chunk.first_column + static_cast<int>(i);
    const uint16_t azimuth_s = static_cast<uint16_t>(static_cast<int64_t>(c) * 36000 / columns_ % 36000);
    add_firing(v::sensor_azimuth_of(azimuth_s, v::Mount::kInverted), &distances_[i * v::kLasers], t_us, out);
  }
  have_last_ = true;
  last_column_ = first + n - 1;
}

UdpSender::UdpSender(const char* ipv4, uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  if (inet_pton(AF_INET, ipv4, &a.sin_addr) != 1) {
    error_ = std::string("not an IPv4 address: ") + ipv4;
    return;
  }
  std::memcpy(address_, &a, sizeof a);
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) error_ = std::string("socket: ") + std::strerror(errno);
}

UdpSender::~UdpSender() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpSender::send(const uint8_t* data, size_t size) {
  if (fd_ < 0) {
    ++errors_;
    return false;
  }
  const ssize_t n = ::sendto(fd_, data, size, MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(address_), sizeof(sockaddr_in));
  if (n != static_cast<ssize_t>(size)) {
    ++errors_;
    return false;
  }
  ++sent_;
  return true;
}

Vlp16Emitter::Vlp16Emitter(uint16_t udp_port, int columns, double rotation_hz)
    : stream_(columns, rotation_hz), sender_("127.0.0.1", udp_port) {}

void Vlp16Emitter::emit(const LidarChunk& chunk, uint64_t t_unix_us) {
  packets_.clear();
  stream_.add(chunk, t_unix_us, packets_);
  for (const Vlp16Bytes& p : packets_) sender_.send(p.data(), p.size());
}

}  // namespace muitare::sim::hil
