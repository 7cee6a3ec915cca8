// Sending one packet on a non-blocking descriptor with a deadline (shared by the OS ports):
// try now; if the socket is full, poll for POLLOUT until the deadline on the monotonic clock.
#pragma once

#include <cstddef>

#include "shared/can/can_port.hpp"

namespace muitare::bus {

// On kError, `*err` (if non-null) holds the errno of the failed send.
can::SendResult send_packet_until(int fd, const void* data, size_t size, TimeUs deadline_us, int* err);

}  // namespace muitare::bus
