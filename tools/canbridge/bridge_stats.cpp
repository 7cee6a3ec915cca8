#include "tools/canbridge/bridge_stats.hpp"

#include <cstdio>

namespace muitare::canbridge {

void format_stats(const BridgeStats& s, char* buffer, size_t size) {
  char reasons[256] = "";
  size_t at = 0;
  for (size_t i = 1; i < kDecodeErrorCount && at < sizeof(reasons); ++i) {
    if (s.malformed_by_reason[i] == 0) continue;
    const int n = std::snprintf(reasons + at, sizeof(reasons) - at, "%s%s:%llu", at == 0 ? "[" : ",",
                                to_string(static_cast<DecodeError>(i)),
                                static_cast<unsigned long long>(s.malformed_by_reason[i]));
    if (n < 0) break;
    at += static_cast<size_t>(n);
  }
  if (at > 0 && at + 1 < sizeof(reasons)) {
    reasons[at] = ']';
    reasons[at + 1] = '\0';
  }
  auto u = [](uint64_t v) { return static_cast<unsigned long long>(v); };
  std::snprintf(buffer, size,
                "stats bus_rx=%llu bus_tx=%llu bus_tx_errors=%llu net_tx=%llu net_tx_datagrams=%llu "
                "net_tx_errors=%llu net_tx_lost=%llu net_rx=%llu net_rx_datagrams=%llu net_rx_overflows=%llu malformed=%llu%s "
                "not_allowed=%llu dropped_to_net=%llu dropped_to_bus=%llu dropped_no_peer=%llu seq_gaps=%llu "
                "seq_out_of_order=%llu connects=%llu disconnects=%llu connect_failures=%llu",
                u(s.bus_rx_frames), u(s.bus_tx_frames), u(s.bus_tx_errors), u(s.net_tx_frames),
                u(s.net_tx_datagrams), u(s.net_tx_errors), u(s.net_tx_lost), u(s.net_rx_frames),
                u(s.net_rx_datagrams), u(s.net_rx_overflows), u(s.malformed), reasons, u(s.not_allowed), u(s.dropped_to_net),
                u(s.dropped_to_bus), u(s.dropped_no_peer), u(s.seq_gaps), u(s.seq_out_of_order), u(s.connects),
                u(s.disconnects), u(s.connect_failures));
}

}  // namespace muitare::canbridge
