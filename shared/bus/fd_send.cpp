#include "shared/bus/fd_send.hpp"

#include <errno.h>
#include <poll.h>
#include <sys/socket.h>

#include "shared/bus/pollable_port.hpp"

namespace muitare::bus {

can::SendResult send_packet_until(int fd, const void* data, size_t size, TimeUs deadline_us, int* err) {
  for (;;) {
    const ssize_t n = ::send(fd, data, size, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(size)) return can::SendResult::kSent;
    if (n >= 0) {  // a packet socket never sends part of a packet; treat it as an error
      if (err != nullptr) *err = EMSGSIZE;
      return can::SendResult::kError;
    }
    if (errno == EINTR) continue;
    // ENOBUFS is what a full CAN interface queue reports (the qdisc), EAGAIN a full socket buffer.
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != ENOBUFS) {
      if (err != nullptr) *err = errno;
      return can::SendResult::kError;
    }
    const TimeUs now = monotonic_now_us();
    if (now >= deadline_us) return can::SendResult::kNoSpace;
    const TimeUs wait_us = deadline_us - now;
    int timeout_ms = static_cast<int>((wait_us + 999) / 1000);
    if (errno == ENOBUFS) {
      // POLLOUT does not report qdisc space for CAN sockets; retry soon instead of sleeping long.
      timeout_ms = 1;
    }
    pollfd p{fd, POLLOUT, 0};
    ::poll(&p, 1, timeout_ms);
  }
}

}  // namespace muitare::bus
