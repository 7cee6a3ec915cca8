// Lidar obstacles near the robot for the safety layer: 2D points in the agent frame A_i, taken from each
// scan's voxel centroids (scan/voxel_downsampler) at the end of the scan, so no per-point cost is added
// to the downsampler's streaming path and no second scan buffer exists.
//
// A point is an obstacle when its height above the ground plane under the robot (base frame B, so a
// robot on a ramp measures against the ramp) lies in the band SafetyConfig describes (or it is part of
// a vertical face: voxels stacked on one spot), and it lies within window_m of the base. A scan cannot see low obstacles close to the robot (the lowest beam passes over
// them), so points of earlier scans are remembered while they are inside blind_radius_m of the base and
// younger than hold_us; beyond that ring the new scan sees for itself, and what it did not see is gone
// (a teammate that drove away leaves no ghost there).
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/core/agent_config.hpp"
#include "firmware/core/agent_counters.hpp"
#include "firmware/core/scan/voxel_downsampler.hpp"
#include "shared/core/geometry.hpp"

namespace muitare::firmware {

// Obstacle points held (12 B each), one per 10 cm cell of the window (the cells dedupe a scan's stacked
// voxels and the remembered points): walls all round a robot in a 7 m room are about 250 cells.
inline constexpr size_t kMaxObstaclePoints = 384;

struct ObstaclePoint {
  float x = 0, y = 0;     // metres, agent frame A_i
  uint32_t stamp_ms = 0;  // scan time (agent clock, ms, wraps after 49 days: only differences are used)
};


class ObstacleMemory {
 public:
  // T_B_S: the lidar mount. Forgets every point.
  void configure(const SafetyConfig& cfg, const Pose3f& T_B_S);
  void clear() { n_ = 0; }

  // At the end of a scan (the downsampler still holds it), T_A_B the base pose at the scan's end.
  void add_scan(const VoxelDownsampler& scan, const Pose3f& T_A_B, TimeUs stamp, SafetyCounters& c);

  size_t size() const { return n_; }
  const ObstaclePoint* points() const { return pts_; }

 private:
  // A candidate voxel in B (height above the ground plane) and whether it was taken as an obstacle.
  struct Candidate {
    float xb, yb, h;
    bool taken;
  };
  static constexpr size_t kRecent = 8;      // candidates looked back on for a vertical face
  static constexpr float kFaceXyM = 0.15f;  // "the same spot": within this in x and y
  static constexpr float kFaceDzM = 0.08f;  // "clearly different height" (a 9.5 degree ramp rises 2.5 cm in 0.15 m)
  void insert(const Candidate& p, const Pose3f& T_A_B, const float* R_A_B, uint32_t now_ms, SafetyCounters& c);

  // Occupied 10 cm cells of this scan's points around the base (A axes), so a cell holds one point.
  static constexpr int kCells = 80;           // 8 m x 8 m: covers a window_m of up to 4 m
  static constexpr float kCellM = 0.1f;
  bool claim_cell(float dx, float dy);        // false when taken already (or outside the grid)
  uint32_t cells_[kCells * kCells / 32] = {};

  SafetyConfig cfg_{};
  float R_B_S_[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major
  Vec3f t_B_S_{};
  float prefilter_r2_ = 0;  // squared sensor range beyond which no voxel can be in the window
  size_t n_ = 0;
  ObstaclePoint pts_[kMaxObstaclePoints];
};

}  // namespace muitare::firmware
