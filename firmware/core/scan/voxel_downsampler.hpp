// Streamed voxel downsampling of one lidar scan in fixed memory.
//
// Points arrive in chunks (a whole 30k-point scan does not fit the MCU's RAM); each point is cropped
// (non-finite, range, height, self box), then summed into its voxel. One centroid per voxel comes out.
// Voxels live in a dense array (first-seen order) indexed by a fixed open-addressing table of uint16.
//
// Point budget: when a new voxel would exceed the budget, the grid coarsens: the leaf doubles and every
// voxel merges into its parent. Voxel integer coordinates at level L are floor(p / leaf) >> L, so the
// merge is exact: the result equals voxelizing the whole scan at the final leaf, and the final level is
// the smallest one whose voxel count fits the budget. Only at kMaxCoarsenLevels are points dropped.
//
// Key range: |floor(p / leaf)| < 1024 in x and y (11 bits each) and < 512 in z (10 bits); configure()
// refuses ranges that would not fit, so packing never aliases two voxels.
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/config.hpp"
#include "firmware/core/agent_config.hpp"
#include "firmware/core/agent_counters.hpp"
#include "shared/core/geometry.hpp"
#include "shared/core/status.hpp"

namespace muitare::firmware {

class VoxelDownsampler {
 public:
  // Validates and takes the parameters; kInvalidArgument when the range does not fit the key.
  Status configure(const ScanFilterConfig& cfg);

  // Forgets the previous scan's voxels (level back to 0).
  void begin_scan();
  // Streams n points (sensor frame) into the grid, counting each in exactly one of accepted/dropped_*.
  void add(const LidarPoint* points, size_t n, ScanCounters& counters);
  // Centroids of the current voxels, sensor frame, first-seen order; returns how many were written
  // (min of voxel_count() and capacity). The grid is kept until begin_scan().
  size_t centroids(Vec3f* out, size_t capacity) const;

  // Centroid of voxel i < voxel_count() (first-seen order), sensor frame.
  Vec3f centroid(size_t i) const {
    const Voxel& v = voxels_[i];
    const float inv_n = 1.0f / static_cast<float>(v.n);
    return Vec3f{v.sx * inv_n, v.sy * inv_n, v.sz * inv_n};
  }
  // Sum of the points of voxel i (sensor frame) and their number (>= 1): a consumer can range-test a
  // voxel without the division of centroid() (the safety layer's obstacle window).
  Vec3f voxel_sum(size_t i) const { return Vec3f{voxels_[i].sx, voxels_[i].sy, voxels_[i].sz}; }
  uint32_t voxel_points(size_t i) const { return voxels_[i].n; }
  size_t voxel_count() const { return count_; }
  uint8_t level() const { return level_; }
  float leaf_size_m() const { return leaf_m_ * static_cast<float>(1u << level_); }

 private:
  struct Voxel {
    uint32_t key;  // packed level-L integer coordinates
    float sx, sy, sz;
    uint32_t n;
  };
  enum class Insert : uint8_t { kDone, kFull };

  Insert accumulate(uint32_t key, float x, float y, float z);
  bool coarsen();  // false at the coarsest level
  void clear_index();
  static uint32_t slot_of(uint32_t key);

  ScanFilterConfig cfg_{};
  float leaf_m_ = 0.2f;
  float inv_leaf_ = 5.0f;
  float min_r2_ = 0, max_r2_ = 0;
  float self_r2_ = 0;  // squared distance of the self box's farthest corner
  size_t budget_ = config::kMaxKeyframePoints;
  uint8_t level_ = 0;
  size_t count_ = 0;
  Voxel voxels_[config::kMaxKeyframePoints];
  alignas(4) uint16_t index_[config::kVoxelIndexSlots];  // voxel index + 1; 0 = empty slot
};

}  // namespace muitare::firmware
