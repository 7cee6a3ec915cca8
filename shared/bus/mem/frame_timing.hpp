// How long a frame occupies the bus: bit counts per phase for classic CAN and CAN FD frames, with
// bit stuffing either exact (the real stuff bits of this frame's bit sequence, CRC-15 included for
// classic frames) or worst-case (one stuff bit per 4 bits after the first 5: an upper bound).
// Pure functions of the frame and the bit rates; the MemBus uses them for its timing model.
//
// Counted per frame (ISO 11898-1:2015): SOF through EOF plus the 3-bit intermission, so durations
// add up to bus occupancy. Classic: 47 + 8n (11-bit id) or 67 + 8n (29-bit id) bits plus stuff bits
// over SOF..CRC. CAN FD: arbitration phase SOF..BRS at the nominal rate; with BRS, the data phase
// ESI..CRC (stuff count, CRC-17 for n <= 16 or CRC-21, fixed stuff bits 6 or 7) at the data rate; the
// CRC delimiter, ACK, ACK delimiter, EOF and intermission at the nominal rate. Dynamic stuff bits in
// an FD frame cover SOF..data; a stuff bit goes with the phase its position falls in.
#pragma once

#include <cstdint>

#include "shared/can/can_frame.hpp"

namespace muitare::bus {

enum class StuffingModel : uint8_t {
  kExact,      // count the stuff bits this frame really needs
  kWorstCase,  // floor((L - 1) / 4) over the L stuffable bits
};

struct BitRates {
  uint32_t nominal_bps = 1000000;  // arbitration phase (classic CAN: the only rate)
  uint32_t data_bps = 5000000;     // CAN FD data phase, used when the frame has BRS
};

struct FrameBits {
  uint32_t nominal_bits = 0;  // bits sent at the nominal rate, stuff bits included
  uint32_t data_bits = 0;     // bits sent at the data rate (0 unless FD with BRS)
  uint32_t stuff_bits = 0;    // dynamic stuff bits included above (FD fixed stuff bits not included)
  uint32_t total() const { return nominal_bits + data_bits; }
};

// The DLC code of a frame's length (classic: len; FD: 0..15 for 0..64 bytes).
uint8_t dlc_of(const can::Frame& frame);

// The CAN CRC-15 (polynomial 0x4599) over `count` bits, most significant first in `bits` (0/1 values).
uint16_t can_crc15(const uint8_t* bits, uint32_t count);

FrameBits frame_bits(const can::Frame& frame, StuffingModel stuffing);

// Duration in nanoseconds, each phase rounded up to a whole nanosecond.
uint64_t frame_duration_ns(const FrameBits& bits, const BitRates& rates);
inline uint64_t frame_duration_ns(const can::Frame& frame, const BitRates& rates, StuffingModel stuffing) {
  return frame_duration_ns(frame_bits(frame, stuffing), rates);
}

}  // namespace muitare::bus
