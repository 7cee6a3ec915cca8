#include "shared/bus/pollable_port.hpp"

#include <poll.h>
#include <time.h>

namespace muitare::bus {

bool PollablePort::wait_readable(int timeout_ms) const {
  pollfd p{poll_fd(), POLLIN, 0};
  const int n = ::poll(&p, 1, timeout_ms);
  return n > 0 && (p.revents & (POLLIN | POLLHUP | POLLERR)) != 0;
}

TimeUs monotonic_now_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<TimeUs>(ts.tv_sec) * 1000000u + static_cast<TimeUs>(ts.tv_nsec) / 1000u;
}

}  // namespace muitare::bus
