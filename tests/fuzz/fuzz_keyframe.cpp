// Fuzz target: the keyframe chunk decoder. Property: whatever decodes re-encodes to the same bytes.
#include <cmath>
#include <cstring>

#include "shared/protocol/keyframe_codec.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace muitare;
using namespace muitare::protocol;

std::vector<fuzz::Bytes> fuzz::seeds() {
  std::vector<Bytes> out;
  for (size_t n : {size_t{0}, size_t{1}, size_t{7}, size_t{64}}) {
    KeyframeChunkHeader h;
    h.agent = 2;
    h.session = 7;
    h.keyframe_id = static_cast<uint32_t>(n);
    h.chunk_count = 3;
    h.chunk_index = 1;
    h.T_A_S.q = {std::cos(0.2f), 0, std::sin(0.2f), 0};
    std::vector<Vec3f> pts(n);
    for (size_t i = 0; i < n; ++i) pts[i] = {0.37f * float(i), -1.1f * float(i), 0.05f};
    Bytes b(keyframe_chunk_bytes(n));
    if (encode_keyframe_chunk(h, pts.data(), n, b.data(), b.size()).ok()) out.push_back(b);
  }
  return out;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  KeyframeChunkView v;
  if (decode_keyframe_chunk(data, size, v) != Status::kOk) return 0;
  FUZZ_CHECK(v.point_count <= kMaxPointsPerChunk);
  FUZZ_CHECK(size == keyframe_chunk_bytes(v.point_count));
  static Vec3f pts[kMaxPointsPerChunk];
  FUZZ_CHECK(v.copy_points(pts, kMaxPointsPerChunk) == v.point_count);
  for (size_t i = 0; i < v.point_count; ++i)
    FUZZ_CHECK(std::fabs(pts[i].x) <= kPointRangeM + 1e-3f && std::fabs(pts[i].y) <= kPointRangeM + 1e-3f &&
               std::fabs(pts[i].z) <= kPointRangeM + 1e-3f);
  static uint8_t again[kMaxKeyframeChunkBytes];
  const auto r = encode_keyframe_chunk(v.header, pts, v.point_count, again, sizeof again);
  FUZZ_CHECK(r.ok());
  FUZZ_CHECK(*r == size);
  FUZZ_CHECK(std::memcmp(again, data, size) == 0);
  return 0;
}
