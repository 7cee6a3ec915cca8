// Streamed voxel downsampling of one lidar scan in fixed memory.
//
// Points arrive in chunks (a whole 30k-point scan does not fit the MCU's RAM); each point is cropped
// (non-finite, range, height, self box), then summed into its voxel. One centroid per voxel comes out.
// Voxels live in a dense array (first-seen order) indexed by a fixed open-addressing table of uint16.
//
// Point budget: when a new voxel would exceed the budget, the grid coarsens gradually: the leaf grows
// by 2^(1/8) (x1.09) per level and every voxel is re-binned by its centroid into the coarser grid
// (sums and counts merged), so a keyframe keeps using most of its budget (>= 3/4 on dense scans,
// tested) instead of halving it as a leaf doubling did. The coarser grid is not nested in the finer
// one, so the result is not exactly the voxelization of the whole scan at the final leaf; what holds
// instead (tested):
//   - every output point is the exact mean of a disjoint group of the accepted points, and at most
//     one output point lies in each cell of the final grid (its centroid lies in its own cell);
//   - every accepted point is within max_point_offset_m() (per axis) of its group's centroid: the
//     base leaf plus the leaf of every level the grid was re-binned to;
//   - so each output point is within max_point_offset_m() + leaf_size_m() (per axis) of a centroid of
//     the exact voxelization at the final leaf, and each of those within the same of an output point.
// A pass that freed less than a sixteenth of the budget is followed by the next level at once. With
// carry_start_level(true) the first coarsening of a scan jumps close to the previous scan's final
// level (fewer passes). Only at kMaxLevel are points dropped (leaf 1024 x the base).
//
// Key range: |floor(p / leaf)| < 1024 in x and y (11 bits each) and < 512 in z (10 bits) at the base
// leaf (coarser levels only shrink it); configure() refuses ranges that would not fit, so packing
// never aliases two voxels.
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
  // Levels per doubling of the leaf (leaf at level k = base x 2^(k / kLevelsPerDoubling)).
  static constexpr uint8_t kLevelsPerDoubling = 8;
  // The coarsest level: leaf = base x 2^kMaxCoarsenLevels, as with leaf doubling.
  static constexpr uint8_t kMaxLevel = config::kMaxCoarsenLevels * kLevelsPerDoubling;
  // The first coarsening of a scan starts this many levels (half an octave) below the previous
  // scan's final level.
  static constexpr uint8_t kStartMargin = 4;

  // Validates and takes the parameters; kInvalidArgument when the range does not fit the key.
  // Forgets the previous scan (no prediction for the next one).
  Status configure(const ScanFilterConfig& cfg);

  // Forgets the previous scan's voxels (level back to 0); keeps its final level (if it had points)
  // for the start-level carry-over.
  void begin_scan();
  // Start-level carry-over (off by default): the first coarsening of a scan jumps to kStartMargin
  // levels below the previous scan's final level instead of walking up one level at a time. Fewer
  // re-binning passes (about 5 instead of 15-20 per dense scan), but a scan's result then depends on
  // the scan before it, and a scene much sparser than the previous one is underfilled once.
  void carry_start_level(bool on) { carry_start_level_ = on; }
  // Streams n points (sensor frame) into the grid, counting each in exactly one of accepted/dropped_*;
  // every re-binning pass counts one coarsening.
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
  size_t voxel_count() const { return count_; }
  // Current level (0 = base leaf); leaf_size_m() = base leaf x 2^(level / kLevelsPerDoubling).
  uint8_t level() const { return level_; }
  float leaf_size_m() const;
  // Per-axis bound on the distance of any accepted point of this scan from its voxel's centroid.
  float max_point_offset_m() const { return offset_bound_m_; }

 private:
  struct Voxel {
    uint32_t key;  // packed integer coordinates in the current grid
    float sx, sy, sz;
    uint32_t n;
  };
  enum class Insert : uint8_t { kDone, kFull };

  Insert accumulate(uint32_t key, float x, float y, float z);
  // Re-bins to a coarser level (one or more passes, each counted); false at the coarsest level.
  bool coarsen(ScanCounters& counters);
  void rebin_to(uint8_t level);
  void clear_index();
  static uint32_t slot_of(uint32_t key);

  ScanFilterConfig cfg_{};
  float leaf_m_ = 0.2f;
  float inv_base_ = 5.0f;
  float inv_leaf_ = 5.0f;  // of the current level
  float min_r2_ = 0, max_r2_ = 0;
  float self_r2_ = 0;  // squared distance of the self box's farthest corner
  size_t budget_ = config::kMaxKeyframePoints;
  uint8_t level_ = 0;
  size_t count_ = 0;
  uint32_t scan_points_ = 0;   // accepted this scan
  uint8_t scan_level_ = 0;     // level of this scan once it has points
  uint8_t previous_level_ = 0; // final level of the previous scan that had points
  bool carry_start_level_ = false;
  float offset_bound_m_ = 0;
  Voxel voxels_[config::kMaxKeyframePoints];
  alignas(4) uint16_t index_[config::kVoxelIndexSlots];  // voxel index + 1; 0 = empty slot
};

}  // namespace muitare::firmware
