// Integer grid indices packed into one 64-bit key (21 bits per axis, offset binary), for hash maps of
// voxels, columns and cells. Range: +-2^20 indices per axis (+-1048 km at 1 m); outside it is rejected.
#pragma once

#include <cmath>
#include <cstdint>

namespace muitare::explore {

struct Index3 {
  int x = 0, y = 0, z = 0;
  bool operator==(const Index3&) const = default;
};

constexpr int kKeyAxisLimit = 1 << 20;

inline bool index_in_range(const Index3& i) {
  return i.x > -kKeyAxisLimit && i.x < kKeyAxisLimit && i.y > -kKeyAxisLimit && i.y < kKeyAxisLimit &&
         i.z > -kKeyAxisLimit && i.z < kKeyAxisLimit;
}

inline uint64_t pack_key(const Index3& i) {
  constexpr uint64_t mask = (uint64_t{1} << 21) - 1;
  return ((static_cast<uint64_t>(i.x + kKeyAxisLimit) & mask) << 42) |
         ((static_cast<uint64_t>(i.y + kKeyAxisLimit) & mask) << 21) |
         (static_cast<uint64_t>(i.z + kKeyAxisLimit) & mask);
}

inline Index3 unpack_key(uint64_t k) {
  constexpr uint64_t mask = (uint64_t{1} << 21) - 1;
  return {static_cast<int>((k >> 42) & mask) - kKeyAxisLimit, static_cast<int>((k >> 21) & mask) - kKeyAxisLimit,
          static_cast<int>(k & mask) - kKeyAxisLimit};
}

// floor(v / res) as an int, or false when v is not finite or the index is out of the key range.
inline bool grid_index(double v, double res, int* out) {
  if (!std::isfinite(v)) return false;
  const double f = std::floor(v / res);
  if (f <= -kKeyAxisLimit || f >= kKeyAxisLimit) return false;
  *out = static_cast<int>(f);
  return true;
}

}  // namespace muitare::explore
