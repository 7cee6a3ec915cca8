// CRC-32 as in IEEE 802.3 / zlib / PNG (reflected polynomial 0xEDB88320, init and final xor 0xFFFFFFFF;
// check value 0xCBF43926 for "123456789"). Written out because the MCU build has no zlib; the test
// compares it with zlib's crc32 on random data.
#pragma once

#include <cstddef>
#include <cstdint>

namespace muitare::protocol {

// CRC of `len` bytes. Chain over pieces with crc32(piece2, n2, crc32(piece1, n1)).
uint32_t crc32(const uint8_t* data, size_t len, uint32_t previous = 0);

}  // namespace muitare::protocol
