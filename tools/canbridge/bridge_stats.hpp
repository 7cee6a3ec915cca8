// The bridge's counters: everything dropped or refused is counted here, by reason.
#pragma once

#include <cstddef>
#include <cstdint>

#include "tools/canbridge/cannelloni_codec.hpp"

namespace muitare::canbridge {

struct BridgeStats {
  uint64_t bus_rx_frames = 0;       // frames read from the bus
  uint64_t bus_tx_frames = 0;       // frames written to the bus
  uint64_t bus_tx_errors = 0;       // frames the bus refused (e.g. CAN FD on a classic interface)
  uint64_t net_tx_frames = 0;       // frames sent to the peer
  uint64_t net_tx_datagrams = 0;    // UDP datagrams sent
  uint64_t net_tx_errors = 0;       // failed sends (the frames in them are lost, counted in net_tx_lost)
  uint64_t net_tx_lost = 0;
  uint64_t net_rx_frames = 0;       // frames decoded from the peer
  uint64_t net_rx_datagrams = 0;    // well-formed datagrams received
  uint64_t net_rx_overflows = 0;    // UDP datagrams the kernel dropped for lack of receive room
  uint64_t malformed = 0;           // datagrams (UDP) or streams (TCP) refused; by reason below
  uint64_t malformed_by_reason[kDecodeErrorCount] = {};
  uint64_t not_allowed = 0;         // datagrams or connections from hosts outside the allow-list
  uint64_t dropped_to_net = 0;      // bus -> network queue full
  uint64_t dropped_to_bus = 0;      // network -> bus queue full
  uint64_t dropped_no_peer = 0;     // bus frames while no TCP peer was connected
  uint64_t seq_gaps = 0;            // UDP datagrams missing by sequence number
  uint64_t seq_out_of_order = 0;    // UDP datagrams older than one already seen
  uint64_t connects = 0;            // TCP connections negotiated
  uint64_t disconnects = 0;         // TCP connections lost or closed
  uint64_t connect_failures = 0;    // TCP connection attempts that failed

  void count_malformed(DecodeError e) {
    ++malformed;
    ++malformed_by_reason[static_cast<size_t>(e)];
  }
};

// One line, `key=value` pairs, for stderr and for tests to parse:
//   stats bus_rx=.. bus_tx=.. ... malformed=N[reason:n,...] ...
void format_stats(const BridgeStats& s, char* buffer, size_t size);

}  // namespace muitare::canbridge
