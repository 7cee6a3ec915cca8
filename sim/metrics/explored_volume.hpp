// Explored volume: a voxel grid over the world's bounded space. A voxel counts as explored once any
// robot's lidar observed it: a ray passed through it or hit in it, within the coverage range. The
// explorable reference marks the voxels of the free space a robot could observe (see set_explorable).
#pragma once

#include "sim/world/triangle_mesh.hpp"

#include <Eigen/Core>

#include <atomic>
#include <cstdint>
#include <vector>

namespace muitare::sim {

class ExploredVolume {
 public:
  ExploredVolume(const Aabb& bounds, double voxel_m, double coverage_range_m);

  // Thread-safe (several lanes may observe at once; the result is a set union, so it does not depend on
  // the order). A lidar ray from origin (W) along unit dir; `range` is the hit distance, or the max range if no hit.
  // Marks voxels along the ray up to min(range, coverage range): the ones it passed and the one it ends in
  // (the hit voxel when the hit is within the coverage range).
  void observe_ray(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double range, bool hit);
  // Marks voxel p as part of the explorable reference.
  void set_explorable(const Eigen::Vector3d& p);

  int64_t explored_voxels() const { return explored_.load(); }
  int64_t explorable_voxels() const { return explorable_; }
  int64_t explored_explorable_voxels() const { return explored_and_explorable_.load(); }
  double voxel_volume_m3() const { return voxel_ * voxel_ * voxel_; }
  double explored_m3() const { return explored_ * voxel_volume_m3(); }
  double explorable_m3() const { return explorable_ * voxel_volume_m3(); }

  // Grid access (tests, pictures).
  Eigen::Vector3i dims() const { return dims_; }
  bool explored(int ix, int iy, int iz) const { return flags_[index(ix, iy, iz)] & kExplored; }  // between steps
  bool explorable(int ix, int iy, int iz) const { return flags_[index(ix, iy, iz)] & kExplorable; }
  Eigen::Vector3d origin() const { return origin_; }
  double voxel_m() const { return voxel_; }
  double coverage_range_m() const { return range_; }

 private:
  static constexpr uint8_t kExplored = 1, kExplorable = 2;
  size_t index(int ix, int iy, int iz) const { return (static_cast<size_t>(iz) * dims_.y() + iy) * dims_.x() + ix; }
  void mark(size_t i);

  Eigen::Vector3d origin_;
  Eigen::Vector3i dims_;
  double voxel_, range_;
  std::vector<uint8_t> flags_;
  int64_t explorable_ = 0;  // written only by set_explorable (before observing starts)
  std::atomic<int64_t> explored_{0}, explored_and_explorable_{0};
};

}  // namespace muitare::sim
