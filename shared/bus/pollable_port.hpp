// A Port backed by an OS file descriptor (SocketCAN, userspace bus client), so a process can wait
// for frames with poll() instead of spinning. The in-process bus has no descriptor: it is driven by
// MemBus::advance_to().
#pragma once

#include "shared/can/can_port.hpp"

namespace muitare::bus {

class PollablePort : public can::Port {
 public:
  // The descriptor to poll for POLLIN; valid while the port lives.
  virtual int poll_fd() const = 0;
  // Waits until a frame may be readable or timeout_ms passes (-1: forever). True when readable.
  bool wait_readable(int timeout_ms) const;
};

// CLOCK_MONOTONIC in microseconds: the clock of the OS ports (send deadlines, rx timestamps).
TimeUs monotonic_now_us();

}  // namespace muitare::bus
