// CAN frames, layout-identical to Linux `struct can_frame` / `struct canfd_frame`.
// On Linux the kernel's own definitions are used; elsewhere (the MCU build) a same-layout copy,
// checked by static_assert, so frame bytes mean the same thing on every target.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#if defined(__linux__)
#include <linux/can.h>
#else
// Same layout as <linux/can.h> (Linux 6.1 UAPI).
using canid_t = uint32_t;
#define CAN_EFF_FLAG 0x80000000U
#define CAN_RTR_FLAG 0x40000000U
#define CAN_ERR_FLAG 0x20000000U
#define CAN_SFF_MASK 0x000007FFU
#define CAN_EFF_MASK 0x1FFFFFFFU
#define CAN_ERR_MASK 0x1FFFFFFFU
#define CAN_MAX_DLEN 8
#define CANFD_MAX_DLEN 64
#define CANFD_BRS 0x01
#define CANFD_ESI 0x02
#define CANFD_FDF 0x04
struct can_frame {
  canid_t can_id;
  uint8_t len;
  uint8_t __pad;
  uint8_t __res0;
  uint8_t len8_dlc;
  alignas(8) uint8_t data[CAN_MAX_DLEN];
};
struct canfd_frame {
  canid_t can_id;
  uint8_t len;
  uint8_t flags;
  uint8_t __res0;
  uint8_t __res1;
  alignas(8) uint8_t data[CANFD_MAX_DLEN];
};
#define CAN_MTU (sizeof(struct can_frame))
#define CANFD_MTU (sizeof(struct canfd_frame))
#endif

#ifndef CANFD_FDF
#define CANFD_FDF 0x04
#endif

static_assert(sizeof(can_frame) == 16, "can_frame layout");
static_assert(sizeof(canfd_frame) == 72, "canfd_frame layout");
static_assert(offsetof(can_frame, data) == 8, "can_frame layout");
static_assert(offsetof(canfd_frame, data) == 8, "canfd_frame layout");
static_assert(offsetof(canfd_frame, flags) == 5, "canfd_frame layout");

namespace muitare::can {

// One frame as it travels inside the project: always a canfd_frame; a classic frame has
// flags without CANFD_FDF and len <= 8. This is the exact memory a SocketCAN CAN_RAW socket reads.
using Frame = canfd_frame;

inline bool is_fd(const Frame& f) { return (f.flags & CANFD_FDF) != 0; }
inline bool is_extended(const Frame& f) { return (f.can_id & CAN_EFF_FLAG) != 0; }
inline uint32_t raw_id(const Frame& f) {
  return is_extended(f) ? (f.can_id & CAN_EFF_MASK) : (f.can_id & CAN_SFF_MASK);
}

// The valid CAN FD data lengths; a payload of n bytes goes in a frame of fd_round_up(n) bytes.
inline uint8_t fd_round_up(size_t n) {
  static constexpr uint8_t kLens[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  for (uint8_t l : kLens)
    if (n <= l) return l;
  return 64;
}
inline bool valid_fd_len(size_t n) { return n <= 64 && fd_round_up(n) == n; }

// Builds a frame with a 29-bit identifier. `fd` selects CAN FD (with bit-rate switch).
inline Frame make_frame(uint32_t id29, const uint8_t* data, uint8_t len, bool fd) {
  Frame f{};
  f.can_id = (id29 & CAN_EFF_MASK) | CAN_EFF_FLAG;
  f.len = len;
  f.flags = fd ? static_cast<uint8_t>(CANFD_FDF | CANFD_BRS) : 0;
  if (len > 0 && data != nullptr) std::memcpy(f.data, data, len);
  return f;
}

}  // namespace muitare::can
