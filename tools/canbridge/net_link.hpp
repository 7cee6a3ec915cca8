// The network side of the bridge, UDP or TCP, behind one small interface so the bridge's loop does
// not care which. Links never block: they report descriptors to poll and act on readiness.
#pragma once

#include <poll.h>

#include <cstddef>
#include <cstdio>
#include <memory>

#include "shared/bus/error_text.hpp"
#include "shared/core/geometry.hpp"
#include "tools/canbridge/bridge_config.hpp"
#include "tools/canbridge/bridge_stats.hpp"
#include "tools/canbridge/frame_queue.hpp"

namespace muitare::canbridge {

inline constexpr TimeUs kNever = ~TimeUs{0};
inline constexpr size_t kMaxLinkFds = 2;

class NetLink {
 public:
  virtual ~NetLink() = default;
  // Descriptors to poll now (at most kMaxLinkFds) with the events wanted.
  virtual size_t poll_fds(pollfd* out) const = 0;
  // Acts on the poll results of those descriptors (same order); decoded frames go to `to_bus`.
  virtual void on_ready(const pollfd* fds, size_t n, TimeUs now_us, FrameQueue& to_bus) = 0;
  // Sends what is due from `to_net` (all of it when `force`).
  virtual void flush(FrameQueue& to_net, TimeUs now_us, bool force) = 0;
  // Time-driven work (reconnect attempts).
  virtual void tick(TimeUs now_us) = 0;
  // When the link next needs flush() or tick() without a descriptor becoming ready (kNever: no need).
  virtual TimeUs next_deadline(const FrameQueue& to_net) const = 0;
  // True when frames can go to the peer now (UDP: always; TCP: a negotiated connection).
  virtual bool ready() const = 0;
  // The bound local address (the port the kernel chose for --listen 0), for the start-up line.
  virtual sockaddr_in local_address() const = 0;
};

// Opens the link the config asks for (binds, listens, or starts connecting); null with a reason.
std::unique_ptr<NetLink> open_udp_link(const BridgeConfig& config, BridgeStats& stats, bus::ErrorText* error);
std::unique_ptr<NetLink> open_tcp_link(const BridgeConfig& config, BridgeStats& stats, FILE* log,
                                       bus::ErrorText* error);

}  // namespace muitare::canbridge
