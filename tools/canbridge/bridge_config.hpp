// What one muitare-canbridge process does: which bus, which transport, which peer, and its limits.
#pragma once

#include <netinet/in.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "tools/canbridge/cannelloni_codec.hpp"
#include "tools/canbridge/net_address.hpp"

namespace muitare::canbridge {

enum class Transport : uint8_t { kUdp, kTcp };

struct BridgeConfig {
  std::string bus;                  // bus address: socketcan:IF or bus:NAME
  Transport transport = Transport::kUdp;
  bool has_peer = false;            // UDP: where datagrams go; TCP: connect there (client)
  sockaddr_in peer{};
  bool has_listen = false;          // UDP: the local port; TCP: accept there (server)
  sockaddr_in listen{};
  AllowList allow;                  // empty = the peer's host only (UDP, TCP client), anyone (TCP server)
  size_t queue_frames = 4096;       // per direction (bus -> network, network -> bus)
  uint32_t batch_timeout_us = 0;    // UDP: a partial datagram leaves this long after its first frame
                                    // (0: at the end of the poll round that read it)
  size_t max_datagram = kDefaultMaxDatagram;  // UDP payload bytes per datagram sent
  uint32_t reconnect_ms = 500;      // TCP client: pause between connection attempts
  uint32_t stats_period_ms = 0;     // 0 = statistics only on SIGUSR1 and at exit
};

}  // namespace muitare::canbridge
