#include "firmware/linux/vlp16_udp_source.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace muitare::firmware::linux_agent {

namespace {

// Parses decimal digits of [s, end) into out (at most `max`).
bool parse_decimal(const char* s, const char* end, uint32_t max, uint32_t& out) {
  if (s == end || end - s > 5) return false;
  uint32_t v = 0;
  for (const char* p = s; p != end; ++p) {
    if (*p < '0' || *p > '9') return false;
    v = v * 10 + static_cast<uint32_t>(*p - '0');
  }
  if (v > max) return false;
  out = v;
  return true;
}

void say(char* error, size_t size, const char* what) {
  if (error != nullptr && size > 0) std::snprintf(error, size, "%s: %s", what, std::strerror(errno));
}

}  // namespace

Status parse_udp_endpoint(const char* text, UdpEndpoint& out) {
  if (text == nullptr) return Status::kInvalidArgument;
  const char* colon = std::strrchr(text, ':');
  const char* port_text = colon != nullptr ? colon + 1 : text;
  uint32_t port = 0;
  if (!parse_decimal(port_text, port_text + std::strlen(port_text), 65535, port)) return Status::kInvalidArgument;
  UdpEndpoint e;
  e.port = static_cast<uint16_t>(port);
  if (colon != nullptr) {
    char addr[16] = {};
    const size_t n = static_cast<size_t>(colon - text);
    if (n == 0 || n >= sizeof addr) return Status::kInvalidArgument;
    std::memcpy(addr, text, n);
    in_addr a{};
    if (inet_pton(AF_INET, addr, &a) != 1) return Status::kInvalidArgument;
    e.ipv4_host_order = ntohl(a.s_addr);
  }
  out = e;
  return Status::kOk;
}

Vlp16UdpSource::~Vlp16UdpSource() {
  if (fd_ >= 0) ::close(fd_);
}

Status Vlp16UdpSource::open(const char* endpoint, char* error, size_t error_size) {
  UdpEndpoint e;
  if (parse_udp_endpoint(endpoint, e) != Status::kOk) {
    if (error != nullptr && error_size > 0) std::snprintf(error, error_size, "not [IPV4:]PORT: %s", endpoint ? endpoint : "");
    return Status::kInvalidArgument;
  }
  if (fd_ >= 0) ::close(fd_);
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    say(error, error_size, "socket");
    return Status::kIoError;
  }
  // Room for a burst: the agent's loop may be busy for some milliseconds (a VLP-16 sends a packet every
  // 1.3 ms). The kernel caps the request at net.core.rmem_max; a smaller buffer only means drops, counted
  // by the sensor timestamps' gaps.
  const int rcvbuf = 1 << 20;
  (void)::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  // No SO_REUSEADDR: a second agent on the same port must fail here (with it, Linux would let both
  // bind and deliver each datagram to only one of them).
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(e.port);
  a.sin_addr.s_addr = htonl(e.ipv4_host_order);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    say(error, error_size, "bind");
    ::close(fd_);
    fd_ = -1;
    return Status::kIoError;
  }
  socklen_t len = sizeof a;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) == 0) bound_port_ = ntohs(a.sin_port);
  return Status::kOk;
}

bool Vlp16UdpSource::next_chunk(ScanChunk& out) {
  sensor::PointChunk chunk;
  // A chunk may be waiting from the last read (a scan end or a full buffer): hand it out first.
  if (!assembler_.take(chunk, false)) {
    // At most one chunk's worth of datagrams per call: the caller's loop stays responsive in a flood.
    for (size_t i = 0; fd_ >= 0 && i < 4 * sensor::Vlp16ScanAssembler::kChunkPackets && !assembler_.ready(); ++i) {
      const ssize_t n = ::recv(fd_, rx_, sizeof rx_, MSG_DONTWAIT | MSG_TRUNC);
      if (n < 0) {
        if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) ++socket_.recv_errors;
        break;
      }
      ++socket_.datagrams;
      size_t size = static_cast<size_t>(n);
      if (size > sizeof rx_) {  // MSG_TRUNC gives the real length: keep it, the decoder refuses it
        ++socket_.oversize;
        size = sizeof rx_;
      }
      assembler_.add(rx_, size, clock_.now_us());
    }
    if (!assembler_.take(chunk, true)) return false;
  }
  out.points = chunk.points;
  out.count = chunk.count;
  out.stamp_us = chunk.stamp_us;
  out.end_of_scan = chunk.end_of_scan;
  return true;
}

}  // namespace muitare::firmware::linux_agent
