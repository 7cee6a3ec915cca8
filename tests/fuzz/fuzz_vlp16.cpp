// Fuzz target: the VLP-16 packet decoder and the scan assembly behind it. Properties: whatever decodes
// re-encodes to the same bytes; the assembler's chunks hold only points a VLP-16 can produce.
#include <cmath>
#include <cstring>

#include "shared/sensor/vlp16.hpp"
#include "shared/sensor/vlp16_scan_assembler.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace muitare;
using namespace muitare::sensor;

std::vector<fuzz::Bytes> fuzz::seeds() {
  std::vector<Bytes> out;
  for (int mode : {0x37, 0x38, 0x39}) {
    vlp16::Packet p;
    p.mode = static_cast<vlp16::ReturnMode>(mode);
    p.timestamp_us = 3599999000u;
    for (size_t k = 0; k < vlp16::kBlocks; ++k) {
      const size_t step = mode == 0x39 ? k / 2 : k;
      p.blocks[k].azimuth_cdeg = static_cast<uint16_t>((35800 + step * 40) % 36000);  // wraps inside
      for (size_t f = 0; f < 2; ++f)
        for (size_t l = 0; l < vlp16::kLasers; ++l) {
          p.blocks[k].distance[f][l] = static_cast<uint16_t>((k * 997 + f * 31 + l * 3001) % 65536);
          p.blocks[k].reflectivity[f][l] = static_cast<uint8_t>(l * 16);
        }
    }
    Bytes b(vlp16::kPacketBytes);
    if (vlp16::encode(p, b.data(), b.size()) == Status::kOk) out.push_back(b);
  }
  return out;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static vlp16::Packet p;
  if (vlp16::decode(data, size, p) == Status::kOk) {
    static uint8_t again[vlp16::kPacketBytes];
    FUZZ_CHECK(size == vlp16::kPacketBytes);
    FUZZ_CHECK(vlp16::encode(p, again, sizeof again) == Status::kOk);
    FUZZ_CHECK(std::memcmp(again, data, size) == 0);
  }
  // The assembler keeps its state across inputs, as across datagrams of a stream.
  static Vlp16ScanAssembler assembler;
  static TimeUs now = 0;
  assembler.add(data, size, ++now);
  PointChunk c;
  while (assembler.take(c, true)) {
    FUZZ_CHECK(c.count <= Vlp16ScanAssembler::kChunkPoints);
    for (size_t i = 0; i < c.count; ++i) {
      const LidarPoint& q = c.points[i];
      FUZZ_CHECK(q.ring < vlp16::kLasers && q.azimuth_cdeg < vlp16::kAzimuthFull);
      FUZZ_CHECK(std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z));
      FUZZ_CHECK(std::fabs(q.x) < 131.1f && std::fabs(q.y) < 131.1f && std::fabs(q.z) < 131.1f);
    }
  }
  const Vlp16Counters& n = assembler.counters();
  FUZZ_CHECK(n.accepted + n.rejected() + n.duplicates + n.out_of_order + n.not_taken == n.packets);
  return 0;
}
