#include "shared/bus/mem/frame_timing.hpp"

namespace muitare::bus {
namespace {

// The unstuffed bits of a frame from SOF up to the end of its stuffable region, MSB first.
// Classic: SOF..CRC (CRC computed here). FD: SOF..data (the fixed-stuffed CRC part is counted apart).
struct BitSequence {
  uint8_t bits[1 + 36 + 5 + 64 * 8 + 15] = {};
  uint32_t count = 0;
  uint32_t data_phase_start = 0;  // index of the first data-phase bit (FD: ESI); == count if none
  // Classic CAN stuffs after the last CRC bit too; in CAN FD the fixed stuff bit in front of the
  // stuff count takes the place of a dynamic one after the last data bit.
  bool stuff_after_last = true;

  void push(uint32_t value, uint32_t width) {
    for (uint32_t i = width; i-- > 0;) bits[count++] = static_cast<uint8_t>((value >> i) & 1u);
  }
};

BitSequence build_sequence(const can::Frame& f) {
  BitSequence s;
  const bool fd = can::is_fd(f);
  const bool ext = can::is_extended(f);
  const bool rtr = !fd && (f.can_id & CAN_RTR_FLAG) != 0;
  const uint32_t id = can::raw_id(f);
  s.push(0, 1);  // SOF
  if (ext) {
    s.push(id >> 18, 11);
    s.push(1, 1);  // SRR
    s.push(1, 1);  // IDE
    s.push(id & 0x3FFFFu, 18);
  } else {
    s.push(id, 11);
  }
  if (fd) {
    s.push(0, 1);  // RRS
    if (!ext) s.push(0, 1);  // IDE
    s.push(1, 1);  // FDF
    s.push(0, 1);  // res
    s.push((f.flags & CANFD_BRS) != 0 ? 1 : 0, 1);
    s.data_phase_start = s.count;
    s.push((f.flags & CANFD_ESI) != 0 ? 1 : 0, 1);
  } else {
    s.push(rtr ? 1 : 0, 1);  // RTR
    if (ext) {
      s.push(0, 1);  // r1
    } else {
      s.push(0, 1);  // IDE
    }
    s.push(0, 1);  // r0
  }
  s.push(dlc_of(f), 4);
  if (!rtr) {
    for (uint32_t i = 0; i < f.len; ++i) s.push(f.data[i], 8);
  }
  if (!fd) {
    s.push(can_crc15(s.bits, s.count), 15);
    s.data_phase_start = s.count;
  } else {
    s.stuff_after_last = false;
  }
  return s;
}

// Stuff bits of the sequence: after five equal bits in a row (stuff bits included) the complement
// is inserted. Returns the total and, in `data_phase`, those whose position is in the data phase.
uint32_t exact_stuff_bits(const BitSequence& s, uint32_t* data_phase) {
  uint32_t stuffed = 0;
  uint32_t in_data = 0;
  uint8_t last = 2;
  uint32_t run = 0;
  for (uint32_t i = 0; i < s.count; ++i) {
    const uint8_t b = s.bits[i];
    if (b == last) {
      ++run;
    } else {
      last = b;
      run = 1;
    }
    if (run == 5) {
      if (i + 1 == s.count && !s.stuff_after_last) break;
      ++stuffed;
      // A stuff bit after the BRS bit is already sent at the data rate.
      if (i + 1 >= s.data_phase_start) ++in_data;
      last = static_cast<uint8_t>(1 - b);
      run = 1;
    }
  }
  *data_phase = in_data;
  return stuffed;
}

uint32_t worst_stuff_bits(const BitSequence& s, uint32_t* data_phase) {
  if (s.count == 0) {
    *data_phase = 0;
    return 0;
  }
  // Worst case: a stuff bit after unstuffed bit 4, 8, 12, ...
  const uint32_t last = s.stuff_after_last ? s.count - 1 : (s.count >= 2 ? s.count - 2 : 0);
  const uint32_t total = last / 4;
  const uint32_t nominal = s.data_phase_start >= 2 ? (s.data_phase_start - 2) / 4 : 0;
  *data_phase = total > nominal ? total - nominal : 0;
  return total;
}

uint64_t ceil_div(uint64_t a, uint64_t b) { return (a + b - 1) / b; }

}  // namespace

uint8_t dlc_of(const can::Frame& frame) {
  if (!can::is_fd(frame)) return frame.len > 8 ? 8 : frame.len;
  static constexpr uint8_t kLens[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  for (uint8_t d = 0; d < 16; ++d)
    if (frame.len <= kLens[d]) return d;
  return 15;
}

uint16_t can_crc15(const uint8_t* bits, uint32_t count) {
  uint16_t crc = 0;
  for (uint32_t i = 0; i < count; ++i) {
    const bool next = ((bits[i] & 1u) ^ ((crc >> 14) & 1u)) != 0;
    crc = static_cast<uint16_t>((crc << 1) & 0x7FFFu);
    if (next) crc ^= 0x4599u;
  }
  return crc;
}

FrameBits frame_bits(const can::Frame& frame, StuffingModel stuffing) {
  const BitSequence s = build_sequence(frame);
  uint32_t stuff_data = 0;
  const uint32_t stuff = stuffing == StuffingModel::kExact ? exact_stuff_bits(s, &stuff_data)
                                                           : worst_stuff_bits(s, &stuff_data);
  FrameBits out;
  out.stuff_bits = stuff;
  constexpr uint32_t kTail = 1 + 1 + 1 + 7 + 3;  // CRC delimiter, ACK, ACK delimiter, EOF, intermission
  if (!can::is_fd(frame)) {
    out.nominal_bits = s.count + stuff + kTail;
    return out;
  }
  const uint32_t crc_bits = frame.len <= 16 ? 17u : 21u;
  const uint32_t fixed_stuff = frame.len <= 16 ? 6u : 7u;
  const uint32_t crc_field = 4 + crc_bits + fixed_stuff;  // stuff count, CRC, fixed stuff bits
  const uint32_t arbitration = s.data_phase_start + (stuff - stuff_data);
  const uint32_t data_phase = (s.count - s.data_phase_start) + stuff_data + crc_field;
  if ((frame.flags & CANFD_BRS) != 0) {
    out.nominal_bits = arbitration + kTail;
    out.data_bits = data_phase;
  } else {
    out.nominal_bits = arbitration + data_phase + kTail;
  }
  return out;
}

uint64_t frame_duration_ns(const FrameBits& bits, const BitRates& rates) {
  uint64_t ns = ceil_div(uint64_t{bits.nominal_bits} * 1000000000ull, rates.nominal_bps);
  if (bits.data_bits > 0) ns += ceil_div(uint64_t{bits.data_bits} * 1000000000ull, rates.data_bps);
  return ns;
}

}  // namespace muitare::bus
