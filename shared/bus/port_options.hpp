// Options common to every bus port. A field a bus cannot honour is documented where it is ignored.
#pragma once

#include <cstddef>
#include <cstdint>

#include "shared/can/can_frame.hpp"

namespace muitare::bus {

struct PortOptions {
  static constexpr size_t kMaxFilters = 16;

  // Receive this port's own sent frames too, like CAN_RAW_RECV_OWN_MSGS (delivered in bus order).
  bool receive_own = false;
  // SocketCAN only: report error frames through receive() as frames with CAN_ERR_FLAG (they are
  // always counted in counters().errors).
  bool deliver_error_frames = false;
  // Acceptance filters as struct can_filter (frame passes when (id & mask) == (filter.id & mask)).
  // Zero filters means "accept everything". SocketCAN hands them to the kernel; the other buses
  // apply the same rule in userspace.
  can_filter filters[kMaxFilters] = {};
  uint8_t filter_count = 0;

  bool add_filter(canid_t id, canid_t mask) {
    if (filter_count >= kMaxFilters) return false;
    filters[filter_count++] = can_filter{id, mask};
    return true;
  }
};

// The CAN_RAW rule for filters: a frame passes when any filter matches, or when there are none.
// (CAN_INV_FILTER in a filter id inverts that filter, as the kernel does.)
inline bool filters_accept(const can_filter* filters, size_t count, canid_t id) {
  if (count == 0) return true;
  for (size_t i = 0; i < count; ++i) {
    const bool inverted = (filters[i].can_id & CAN_INV_FILTER) != 0;
    const canid_t fid = filters[i].can_id & ~CAN_INV_FILTER;
    const bool match = (id & filters[i].can_mask) == (fid & filters[i].can_mask);
    if (match != inverted) return true;
  }
  return false;
}

}  // namespace muitare::bus
