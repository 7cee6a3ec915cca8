// Numbered test frames: frame i of a stream in one direction (`base` = the identifier block, so a
// reader can filter on it). Even i: classic, 29-bit, 8 bytes; odd i: CAN FD, 64 bytes, BRS. The
// sequence number is in the first four data bytes, the rest follows from it, so a reader can check
// order and content without keeping what was sent.
#pragma once

#include <cstdint>
#include <cstring>

#include "shared/can/can_frame.hpp"

namespace muitare::testing {

inline constexpr uint32_t kSyncMarker = 0xFFFFFFFFu;  // "are you there": echoed, never counted
inline constexpr uint32_t kDoneMarker = 0xFFFFFFFEu;  // "stop now" for the echo in the VM

inline can::Frame numbered(uint32_t base, uint32_t i) {
  can::Frame f{};
  f.can_id = (base + (i % 256)) | CAN_EFF_FLAG;
  const bool fd = (i % 2) == 1;
  f.len = fd ? 64 : 8;
  f.flags = fd ? CANFD_FDF | CANFD_BRS : 0;
  std::memcpy(f.data, &i, sizeof(i));
  for (int k = 4; k < f.len; ++k) f.data[k] = static_cast<uint8_t>(i + k);
  return f;
}

inline uint32_t sequence_of(const can::Frame& f) {
  uint32_t i = 0;
  std::memcpy(&i, f.data, sizeof(i));
  return i;
}

}  // namespace muitare::testing
