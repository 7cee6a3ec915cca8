#include "firmware/core/scan/voxel_downsampler.hpp"

#include <cstring>

namespace muitare::firmware {
namespace {

constexpr int32_t kXyBias = 1024;  // 11-bit fields
constexpr int32_t kZBias = 512;    // 10-bit field
constexpr uint32_t kIndexBits = [] {
  uint32_t b = 0;
  while ((size_t{1} << b) < config::kVoxelIndexSlots) ++b;
  return b;
}();

// The grid cell of v = p / leaf: floor(v) computed as trunc(v + 1024) - 1024, exact for the integer
// part since v + 1024 > 0 within the key range. The float add rounds to 2^-13 of a cell, so a point
// within 1.2e-4 cells of a cell boundary may land in the neighbour (0.02 mm at a 0.2 m leaf); in
// exchange it saves the compare-and-fix of floor (9 of ~100 instructions per point on the M4).
// Identical on host and MCU (no libm). The reference in the tests uses this definition.
constexpr float kCellBias = 1024.0f;
inline int32_t cell_of(float v) { return static_cast<int32_t>(v + kCellBias) - static_cast<int32_t>(kCellBias); }

inline uint32_t pack(int32_t ix, int32_t iy, int32_t iz) {
  return (static_cast<uint32_t>(ix + kXyBias) << 21) | (static_cast<uint32_t>(iy + kXyBias) << 10) |
         static_cast<uint32_t>(iz + kZBias);
}

inline uint32_t parent(uint32_t key) {
  // Arithmetic shift of each signed coordinate (floor division by 2), then repack.
  const int32_t ix = static_cast<int32_t>(key >> 21) - kXyBias;
  const int32_t iy = static_cast<int32_t>((key >> 10) & 0x7FFu) - kXyBias;
  const int32_t iz = static_cast<int32_t>(key & 0x3FFu) - kZBias;
  return pack(ix >> 1, iy >> 1, iz >> 1);
}

inline float fmax_abs(float a, float b) {
  a = a < 0 ? -a : a;
  b = b < 0 ? -b : b;
  return a > b ? a : b;
}

inline bool finite(float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  return (bits & 0x7F800000u) != 0x7F800000u;
}

}  // namespace

Status VoxelDownsampler::configure(const ScanFilterConfig& cfg) {
  if (!(cfg.leaf_size_m > 0.0f) || !(cfg.min_range_m >= 0.0f) || !(cfg.max_range_m > cfg.min_range_m) ||
      !(cfg.max_z_m > cfg.min_z_m) || cfg.point_budget == 0 || cfg.point_budget > config::kMaxKeyframePoints)
    return Status::kInvalidArgument;
  // Keys must not alias: every kept coordinate is within max_range (x, y) and the z crop (z).
  const float inv = 1.0f / cfg.leaf_size_m;
  const float max_abs_z = cfg.max_z_m > -cfg.min_z_m ? cfg.max_z_m : -cfg.min_z_m;
  if (cfg.max_range_m * inv >= static_cast<float>(kXyBias - 1) ||
      max_abs_z * inv >= static_cast<float>(kZBias - 1))
    return Status::kInvalidArgument;
  cfg_ = cfg;
  leaf_m_ = cfg.leaf_size_m;
  inv_leaf_ = inv;
  min_r2_ = cfg.min_range_m * cfg.min_range_m;
  max_r2_ = cfg.max_range_m * cfg.max_range_m;
  const float sx = fmax_abs(cfg.self_box_min.x, cfg.self_box_max.x), sy = fmax_abs(cfg.self_box_min.y, cfg.self_box_max.y),
              sz = fmax_abs(cfg.self_box_min.z, cfg.self_box_max.z);
  self_r2_ = sx * sx + sy * sy + sz * sz;
  budget_ = cfg.point_budget;
  begin_scan();
  return Status::kOk;
}

void VoxelDownsampler::begin_scan() {
  level_ = 0;
  count_ = 0;
  clear_index();
}

void VoxelDownsampler::clear_index() {
  // Word-wise: newlib-nano's memset is a byte loop (4x the instructions on the MCU).
  constexpr size_t kWords = config::kVoxelIndexSlots / 2;
  static_assert(kWords % 4 == 0, "unrolled by 4");
  using Word = uint32_t __attribute__((may_alias));
  Word* w = reinterpret_cast<Word*>(index_);  // index_ is alignas(4)
  for (size_t i = 0; i < kWords; i += 4) w[i] = w[i + 1] = w[i + 2] = w[i + 3] = 0;
}

uint32_t VoxelDownsampler::slot_of(uint32_t key) { return (key * 2654435761u) >> (32u - kIndexBits); }

inline __attribute__((always_inline)) VoxelDownsampler::Insert VoxelDownsampler::accumulate(uint32_t key, float x, float y, float z) {
  constexpr uint32_t kMask = config::kVoxelIndexSlots - 1;
  uint32_t s = slot_of(key);
  for (;;) {
    const uint16_t e = index_[s];
    if (e == 0) break;
    Voxel& v = voxels_[e - 1];
    if (v.key == key) {
      v.sx += x;
      v.sy += y;
      v.sz += z;
      ++v.n;
      return Insert::kDone;
    }
    s = (s + 1) & kMask;
  }
  if (count_ >= budget_) return Insert::kFull;
  Voxel& v = voxels_[count_];
  v.key = key;
  v.sx = x;
  v.sy = y;
  v.sz = z;
  v.n = 1;
  index_[s] = static_cast<uint16_t>(++count_);
  return Insert::kDone;
}

bool VoxelDownsampler::coarsen() {
  if (level_ >= config::kMaxCoarsenLevels) return false;
  ++level_;
  clear_index();
  // Merge in first-seen order, compacting in place: the write position never passes the read one.
  const size_t old_count = count_;
  count_ = 0;
  constexpr uint32_t kMask = config::kVoxelIndexSlots - 1;
  for (size_t i = 0; i < old_count; ++i) {
    const Voxel src = voxels_[i];
    const uint32_t key = parent(src.key);
    uint32_t s = slot_of(key);
    bool merged = false;
    for (;;) {
      const uint16_t e = index_[s];
      if (e == 0) break;
      Voxel& v = voxels_[e - 1];
      if (v.key == key) {
        v.sx += src.sx;
        v.sy += src.sy;
        v.sz += src.sz;
        v.n += src.n;
        merged = true;
        break;
      }
      s = (s + 1) & kMask;
    }
    if (merged) continue;
    Voxel& dst = voxels_[count_];
    dst = src;
    dst.key = key;
    index_[s] = static_cast<uint16_t>(++count_);
  }
  return true;
}

void VoxelDownsampler::add(const LidarPoint* points, size_t n, ScanCounters& c) {
  c.points_in += static_cast<uint32_t>(n);
  const Vec3f bmin = cfg_.self_box_min, bmax = cfg_.self_box_max;
  const float min_r2 = min_r2_, max_r2 = max_r2_, self_r2 = self_r2_, inv = inv_leaf_;
  const float min_z = cfg_.min_z_m, max_z = cfg_.max_z_m;
  uint32_t accepted = 0;
  for (size_t i = 0; i < n; ++i) {
    const float x = points[i].x, y = points[i].y, z = points[i].z;
    const float r2 = x * x + y * y + z * z;
    // One test for the common case: NaN and inf fail `r2 <= max_r2` too; classify only the rejects.
    if (!(r2 <= max_r2)) {
      if (!finite(x) || !finite(y) || !finite(z))
        ++c.dropped_non_finite;
      else
        ++c.dropped_too_far;
      continue;
    }
    if (r2 < min_r2) {
      ++c.dropped_too_near;
      continue;
    }
    if (z < min_z || z > max_z) {
      ++c.dropped_height;
      continue;
    }
    // The self box is tested only within its bounding sphere (most returns are far beyond it).
    if (r2 <= self_r2 && x >= bmin.x && x <= bmax.x && y >= bmin.y && y <= bmax.y && z >= bmin.z && z <= bmax.z) {
      ++c.dropped_self_hit;
      continue;
    }
    const int32_t fx = cell_of(x * inv), fy = cell_of(y * inv), fz = cell_of(z * inv);
    for (;;) {
      const uint32_t key = pack(fx >> level_, fy >> level_, fz >> level_);
      if (accumulate(key, x, y, z) == Insert::kDone) {
        ++accepted;
        break;
      }
      if (!coarsen()) {
        ++c.dropped_budget;
        break;
      }
      ++c.coarsenings;
    }
  }
  c.accepted += accepted;
}

size_t VoxelDownsampler::centroids(Vec3f* out, size_t capacity) const {
  const size_t n = count_ < capacity ? count_ : capacity;
  for (size_t i = 0; i < n; ++i) out[i] = centroid(i);
  return n;
}

}  // namespace muitare::firmware
