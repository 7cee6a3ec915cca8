// Line of sight in the local horizon: a dense grid over the horizon box holding, per cell, the height range
// of the obstacle (non-ground) surface voxels in it. A ray sample is blocked when it falls in an occupied
// cell within that height range (plus a margin), so rays graze the ground freely but not walls or slabs.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace muitare::explore {

class OcclusionGrid {
 public:
  OcclusionGrid(const Eigen::Vector3f& min_corner, const Eigen::Vector3f& max_corner, float res);
  // An obstacle voxel (of the world's voxel grid, edge res) whose points span [z_min, z_max]; p inside it.
  void add_obstacle(const Eigen::Vector3f& p, float z_min, float z_max);
  // True when nothing blocks the segment from `from` to `to`, ignoring skip_start metres at its start and
  // skip_end metres at its end (the target's own voxel).
  bool line_of_sight(const Eigen::Vector3f& from, const Eigen::Vector3f& to, float skip_start, float skip_end) const;
  bool blocked_at(const Eigen::Vector3f& p) const;

 private:
  int index(const Eigen::Vector3f& p) const;
  Eigen::Vector3f min_;
  float res_;
  int nx_, ny_, nz_;
  std::vector<float> lo_, hi_;  // lo > hi: empty
};

}  // namespace muitare::explore
