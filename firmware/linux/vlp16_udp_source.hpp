// The agent's lidar on Linux: a Velodyne VLP-16 sending data packets over UDP (its default port 2368;
// the hardware-in-loop simulator plays one per robot on 127.0.0.1). A non-blocking socket bound to
// [ADDR:]PORT; every datagram goes through the validating scan assembler (shared/sensor), which drops
// and counts malformed, short, duplicated and late packets and cuts scans at the azimuth wrap.
// Static buffers only: the object holds them (make it a static object, as the agent is).
#pragma once

#include <cstdint>

#include "firmware/core/ports.hpp"
#include "shared/core/status.hpp"
#include "shared/sensor/vlp16_scan_assembler.hpp"

namespace muitare::firmware::linux_agent {

// "[ADDR:]PORT": an IPv4 address (default 0.0.0.0, any) and a port (0 = any free one, for tests).
struct UdpEndpoint {
  uint32_t ipv4_host_order = 0;
  uint16_t port = 0;
};
// kInvalidArgument for anything else (names, IPv6, ports above 65535, trailing characters).
Status parse_udp_endpoint(const char* text, UdpEndpoint& out);

struct UdpSocketCounters {
  uint32_t datagrams = 0;    // received
  uint32_t oversize = 0;     // longer than the receive buffer (then refused by the decoder as length)
  uint32_t recv_errors = 0;  // errors other than "nothing to read"
};

class Vlp16UdpSource final : public LidarSource {
 public:
  static constexpr size_t kMaxDatagram = 2048;  // a VLP-16 payload is 1206; more is garbage

  Vlp16UdpSource(Clock& clock, const sensor::Vlp16ScanAssembler::Config& config) : clock_(clock), assembler_(config) {}
  ~Vlp16UdpSource() override;
  Vlp16UdpSource(const Vlp16UdpSource&) = delete;
  Vlp16UdpSource& operator=(const Vlp16UdpSource&) = delete;

  // Binds the socket; kInvalidArgument for a bad endpoint text, kIoError when the OS refuses (the
  // reason in `error`, errno text, when non-null with `error_size` > 0).
  Status open(const char* endpoint, char* error = nullptr, size_t error_size = 0);
  bool is_open() const { return fd_ >= 0; }
  int poll_fd() const { return fd_; }
  uint16_t bound_port() const { return bound_port_; }

  // Reads what has arrived (without blocking) and hands out the next chunk: a full one, a scan end, or
  // whatever is held once the socket is drained. The chunk is valid until the next call.
  bool next_chunk(ScanChunk& out) override;

  const sensor::Vlp16Counters& counters() const { return assembler_.counters(); }
  const UdpSocketCounters& socket_counters() const { return socket_; }

 private:
  Clock& clock_;
  sensor::Vlp16ScanAssembler assembler_;
  UdpSocketCounters socket_;
  int fd_ = -1;
  uint16_t bound_port_ = 0;
  uint8_t rx_[kMaxDatagram];
};

}  // namespace muitare::firmware::linux_agent
