// The timing model against frame lengths computed by hand (ISO 11898-1 field by field).
#include "shared/bus/mem/frame_timing.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace muitare::bus {
namespace {

can::Frame classic(uint32_t id, bool ext, std::initializer_list<uint8_t> data) {
  can::Frame f{};
  f.can_id = ext ? (id | CAN_EFF_FLAG) : id;
  f.len = static_cast<uint8_t>(data.size());
  size_t i = 0;
  for (uint8_t b : data) f.data[i++] = b;
  return f;
}

can::Frame fd(uint32_t id, bool ext, uint8_t len, uint8_t fill, bool brs) {
  can::Frame f{};
  f.can_id = ext ? (id | CAN_EFF_FLAG) : id;
  f.len = len;
  f.flags = static_cast<uint8_t>(CANFD_FDF | (brs ? CANFD_BRS : 0));
  std::memset(f.data, fill, len);
  return f;
}

TEST(FrameTiming, Crc15MatchesTheCatalogueCheckValue) {
  // CRC-15/CAN over the ASCII bytes "123456789" is 0x059E (reveng CRC catalogue).
  uint8_t bits[72];
  const char* s = "123456789";
  for (int i = 0; i < 9; ++i)
    for (int b = 0; b < 8; ++b) bits[i * 8 + b] = static_cast<uint8_t>((s[i] >> (7 - b)) & 1);
  EXPECT_EQ(can_crc15(bits, 72), 0x059E);
}

TEST(FrameTiming, ClassicWorstCaseIsTheTextbookBound) {
  // 11-bit id: 47 + 8n bits, stuff bound floor((34 + 8n - 1) / 4).
  // n = 8: 111 + 24 = 135 bits; n = 0: 47 + 8 = 55 bits.
  EXPECT_EQ(frame_bits(classic(0x123, false, {1, 2, 3, 4, 5, 6, 7, 8}), StuffingModel::kWorstCase).total(), 135u);
  EXPECT_EQ(frame_bits(classic(0x123, false, {}), StuffingModel::kWorstCase).total(), 55u);
  // 29-bit id: 67 + 8n bits, bound floor((54 + 8n - 1) / 4). n = 8: 131 + 29 = 160 bits = 160 us at 1 Mbit/s.
  const can::Frame f = classic(0x1F334455, true, {1, 2, 3, 4, 5, 6, 7, 8});
  EXPECT_EQ(frame_bits(f, StuffingModel::kWorstCase).total(), 160u);
  EXPECT_EQ(frame_duration_ns(f, BitRates{}, StuffingModel::kWorstCase), 160000u);
  BitRates slow;
  slow.nominal_bps = 500000;
  EXPECT_EQ(frame_duration_ns(f, slow, StuffingModel::kWorstCase), 320000u);
}

TEST(FrameTiming, ClassicExactStuffing) {
  // Expected values from a separate bit-by-bit reference (a few lines of Python building SOF..CRC,
  // CRC-15 and the stuffing rule, kept in docs/buses.md), not from this code.
  // 123#DEADBEEF: 66 stuffable bits, 2 stuff bits, 66 + 2 + 13 = 81 bits.
  const FrameBits a = frame_bits(classic(0x123, false, {0xDE, 0xAD, 0xBE, 0xEF}), StuffingModel::kExact);
  EXPECT_EQ(a.stuff_bits, 2u);
  EXPECT_EQ(a.total(), 81u);
  EXPECT_EQ(a.data_bits, 0u);
  // 000#0000000000000000: runs of zeros stuff once per 5 bits: 16 stuff bits, 98 + 16 + 13 = 127.
  const FrameBits z = frame_bits(classic(0x000, false, {0, 0, 0, 0, 0, 0, 0, 0}), StuffingModel::kExact);
  EXPECT_EQ(z.stuff_bits, 16u);
  EXPECT_EQ(z.total(), 127u);
  // 7FF#FF..FF: 15 stuff bits, 126 bits.
  EXPECT_EQ(frame_bits(classic(0x7FF, false, {255, 255, 255, 255, 255, 255, 255, 255}), StuffingModel::kExact).total(),
            126u);
  // 1F334455#0011223344556677: 118 stuffable bits, 4 stuff bits, 135 bits.
  EXPECT_EQ(frame_bits(classic(0x1F334455, true, {0, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77}), StuffingModel::kExact)
                .total(),
            135u);
  // Exact never exceeds worst case.
  const can::Frame w = classic(0x1F334455, true, {0, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77});
  EXPECT_LE(frame_bits(w, StuffingModel::kExact).total(), frame_bits(w, StuffingModel::kWorstCase).total());
}

TEST(FrameTiming, FdEmptyFrameByHand) {
  // 000##1 (11-bit id 0, BRS, no data). Unstuffed: SOF + 11 id + RRS + IDE = 14 zeros, FDF 1, res 0,
  // BRS 1 | ESI 0, DLC 0000. Stuff bits after zeros 5 and 10 (arbitration); ESI + DLC make five zeros
  // at the very end of the dynamic region, where the fixed stuff bit stands instead: none there.
  // Nominal: 17 + 2 stuff + 13 (CRC delimiter, ACK, delimiter, EOF 7, intermission 3) = 32 bits.
  // Data: ESI 1 + DLC 4 + stuff count 4 + CRC-17 + 6 fixed stuff bits = 32 bits.
  const FrameBits b = frame_bits(fd(0x000, false, 0, 0, true), StuffingModel::kExact);
  EXPECT_EQ(b.stuff_bits, 2u);
  EXPECT_EQ(b.nominal_bits, 32u);
  EXPECT_EQ(b.data_bits, 32u);
  // 32 bits at 1 Mbit/s + 32 bits at 5 Mbit/s = 32 us + 6.4 us.
  EXPECT_EQ(frame_duration_ns(b, BitRates{}), 38400u);
  // Without BRS everything is at the nominal rate, and the BRS bit is 0: res, BRS, ESI and DLC make
  // seven zeros after FDF, one more stuff bit after the fifth: 64 + 1 = 65 bits, 65 us.
  EXPECT_EQ(frame_duration_ns(fd(0x000, false, 0, 0, false), BitRates{}, StuffingModel::kExact), 65000u);
}

TEST(FrameTiming, FdWorstCase64Bytes) {
  // 29-bit id, 64 bytes, BRS. Arbitration SOF..BRS = 36 bits, data region ESI + DLC + 512 = 517 bits;
  // dynamic region 553 bits, worst case floor((553 - 2) / 4) = 137 stuff bits (none after the last bit),
  // of which floor((36 - 2) / 4) = 8 in the arbitration phase.
  // Nominal 36 + 8 + 13 = 57 bits; data 517 + 129 + 4 + 21 (CRC-21) + 7 fixed = 678 bits.
  const FrameBits b = frame_bits(fd(0x1F334455, true, 64, 0x55, true), StuffingModel::kWorstCase);
  EXPECT_EQ(b.stuff_bits, 137u);
  EXPECT_EQ(b.nominal_bits, 57u);
  EXPECT_EQ(b.data_bits, 678u);
  EXPECT_EQ(frame_duration_ns(b, BitRates{}), 57000u + 135600u);
}

TEST(FrameTiming, FdAlternatingPayloadNeedsNoDataStuffing) {
  // 0x55 bytes alternate every bit: no stuff bits in the data field. 29-bit id 0x1F334455:
  // exact stuffing must stay below the worst case and count only the arbitration run(s).
  const FrameBits exact = frame_bits(fd(0x1F334455, true, 64, 0x55, true), StuffingModel::kExact);
  EXPECT_LT(exact.stuff_bits, 8u);
  EXPECT_EQ(exact.data_bits, 517u + 32u);
}

TEST(FrameTiming, DlcCodes) {
  EXPECT_EQ(dlc_of(fd(1, true, 12, 0, true)), 9);
  EXPECT_EQ(dlc_of(fd(1, true, 64, 0, true)), 15);
  EXPECT_EQ(dlc_of(fd(1, true, 8, 0, true)), 8);
  EXPECT_EQ(dlc_of(classic(1, false, {1, 2})), 2);
  // CRC-17 up to 16 bytes, CRC-21 above: 16 -> 20 bytes adds 32 data bits + 4 CRC + 1 fixed stuff bit.
  const FrameBits a = frame_bits(fd(0x7FF, false, 16, 0x55, true), StuffingModel::kExact);
  const FrameBits b = frame_bits(fd(0x7FF, false, 20, 0x55, true), StuffingModel::kExact);
  EXPECT_EQ(b.data_bits - a.data_bits, 32u + 4u + 1u);
}

}  // namespace
}  // namespace muitare::bus
