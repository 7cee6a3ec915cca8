// Fuzz target: the path decoder. Property: whatever decodes re-encodes to the same bytes.
#include <cstring>

#include "shared/protocol/path_codec.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace muitare;
using namespace muitare::protocol;

std::vector<fuzz::Bytes> fuzz::seeds() {
  std::vector<Bytes> out;
  for (uint16_t n : {0, 1, 5, 128}) {
    static Path p;
    p.agent = 3;
    p.flags = kPathReturnHome;
    p.session = 99;
    p.sequence = n;
    p.waypoint_count = n;
    for (uint16_t i = 0; i < n; ++i) p.waypoints[i] = {float(i), -float(i) / 3, 0.25f, static_cast<uint16_t>(i * 10)};
    Bytes b(path_bytes(n));
    if (encode_path(p, b.data(), b.size()).ok()) out.push_back(b);
  }
  return out;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Path p;
  if (decode_path(data, size, p) != Status::kOk) return 0;
  FUZZ_CHECK(p.waypoint_count <= kMaxWaypoints);
  static uint8_t again[kMaxPathBytes];
  const auto r = encode_path(p, again, sizeof again);
  FUZZ_CHECK(r.ok());
  FUZZ_CHECK(*r == size);
  FUZZ_CHECK(std::memcmp(again, data, size) == 0);
  return 0;
}
