// Hand-built VLP-16 payloads for the tests: bytes written at their offsets directly (not through the
// encoder under test), so the codec is checked against the layout, not against itself.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace muitare::sensor::test {

using Payload = std::vector<uint8_t>;

inline void put16(Payload& b, size_t at, uint16_t v) {
  b[at] = static_cast<uint8_t>(v);
  b[at + 1] = static_cast<uint8_t>(v >> 8);
}
inline void put32(Payload& b, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<uint8_t>(v >> (8 * i));
}

// Distance of (block, firing, laser) in the hand-built packets: distinct and nonzero unless a test
// asks for holes (laser 5 of firing 1 has no return).
inline uint16_t test_distance(uint32_t packet_seed, size_t block, size_t firing, size_t laser) {
  if (firing == 1 && laser == 5) return 0;
  return static_cast<uint16_t>(1000 + (packet_seed * 7 + block * 32 + firing * 16 + laser) % 20000);
}

// A single-return packet: block k at azimuth (azimuth0 + k * step) mod 36000.
inline Payload make_packet(uint32_t timestamp_us, uint16_t azimuth0, uint16_t step, uint8_t mode = 0x37,
                           uint32_t seed = 0) {
  Payload b(1206, 0);
  for (size_t k = 0; k < 12; ++k) {
    const size_t o = k * 100;
    b[o] = 0xFF;
    b[o + 1] = 0xEE;
    put16(b, o + 2, static_cast<uint16_t>((azimuth0 + k * step) % 36000));
    for (size_t f = 0; f < 2; ++f)
      for (size_t l = 0; l < 16; ++l) {
        const size_t c = o + 4 + (f * 16 + l) * 3;
        put16(b, c, test_distance(seed, k, f, l));
        b[c + 2] = static_cast<uint8_t>(l + 16 * f);
      }
  }
  put32(b, 1200, timestamp_us);
  b[1204] = mode;
  b[1205] = 0x22;
  return b;
}

// A dual-return packet: pairs of blocks share azimuth0 + pair * step.
inline Payload make_dual_packet(uint32_t timestamp_us, uint16_t azimuth0, uint16_t step) {
  Payload b = make_packet(timestamp_us, azimuth0, step, 0x39);
  for (size_t k = 0; k < 12; ++k) put16(b, k * 100 + 2, static_cast<uint16_t>((azimuth0 + (k / 2) * step) % 36000));
  return b;
}

}  // namespace muitare::sensor::test
