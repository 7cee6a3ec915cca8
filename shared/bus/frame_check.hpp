// What every bus checks before it accepts a frame to send: a length the frame kind allows and an
// identifier that fits its format. (The userspace bus also checks what clients hand it.)
#pragma once

#include "shared/can/can_frame.hpp"

namespace muitare::bus {

inline bool frame_is_valid(const can::Frame& f) {
  if (can::is_fd(f)) {
    if (!can::valid_fd_len(f.len)) return false;
    if ((f.can_id & CAN_RTR_FLAG) != 0) return false;  // CAN FD has no remote frames
  } else if (f.len > CAN_MAX_DLEN) {
    return false;
  }
  if ((f.can_id & CAN_ERR_FLAG) != 0) return false;  // error frames come from controllers, not senders
  if (!can::is_extended(f) && (f.can_id & CAN_EFF_MASK & ~CAN_SFF_MASK) != 0) return false;
  return true;
}

}  // namespace muitare::bus
