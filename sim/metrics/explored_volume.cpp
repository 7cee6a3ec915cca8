#include "sim/metrics/explored_volume.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace muitare::sim {

ExploredVolume::ExploredVolume(const Aabb& bounds, double voxel_m, double coverage_range_m)
    : origin_(bounds.min), voxel_(voxel_m), range_(coverage_range_m) {
  const Eigen::Vector3d size = bounds.size();
  for (int k = 0; k < 3; ++k) dims_[k] = std::max(1, static_cast<int>(std::ceil(size[k] / voxel_m)));
  flags_.assign(static_cast<size_t>(dims_.x()) * dims_.y() * dims_.z(), 0);
}

void ExploredVolume::mark(size_t i) {
  std::atomic_ref<uint8_t> flag(flags_[i]);
  if (flag.load(std::memory_order_relaxed) & kExplored) return;
  const uint8_t before = flag.fetch_or(kExplored, std::memory_order_relaxed);
  if (before & kExplored) return;  // the other lane was first
  explored_.fetch_add(1, std::memory_order_relaxed);
  if (before & kExplorable) explored_and_explorable_.fetch_add(1, std::memory_order_relaxed);
}

void ExploredVolume::set_explorable(const Eigen::Vector3d& p) {
  const Eigen::Vector3d g = (p - origin_) / voxel_;
  const int ix = static_cast<int>(std::floor(g.x())), iy = static_cast<int>(std::floor(g.y())),
            iz = static_cast<int>(std::floor(g.z()));
  if (ix < 0 || iy < 0 || iz < 0 || ix >= dims_.x() || iy >= dims_.y() || iz >= dims_.z()) return;
  uint8_t& f = flags_[index(ix, iy, iz)];
  if (f & kExplorable) return;
  f |= kExplorable;
  ++explorable_;
  if (f & kExplored) explored_and_explorable_.fetch_add(1);
}

void ExploredVolume::observe_ray(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double range, bool hit) {
  const double length = std::min(range, range_);
  // Amanatides-Woo voxel traversal in grid units, clipped to the grid box.
  const Eigen::Vector3d o = (origin - origin_) / voxel_;
  const double len = length / voxel_;
  double t0 = 0, t1 = len;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(dir[k]) < 1e-12) {
      if (o[k] < 0 || o[k] >= dims_[k]) return;
      continue;
    }
    double a = (0 - o[k]) / dir[k], b = (dims_[k] - o[k]) / dir[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  if (t0 > t1) return;
  const Eigen::Vector3d p = o + dir * (t0 + 1e-9);
  Eigen::Vector3i cell;
  Eigen::Vector3i step;
  Eigen::Vector3d t_max, t_delta;
  for (int k = 0; k < 3; ++k) {
    cell[k] = std::clamp(static_cast<int>(std::floor(p[k])), 0, dims_[k] - 1);
    if (dir[k] > 0) {
      step[k] = 1;
      t_delta[k] = 1.0 / dir[k];
      t_max[k] = t0 + (cell[k] + 1 - p[k]) / dir[k];
    } else if (dir[k] < 0) {
      step[k] = -1;
      t_delta[k] = -1.0 / dir[k];
      t_max[k] = t0 + (cell[k] - p[k]) / dir[k];
    } else {
      step[k] = 0;
      t_delta[k] = std::numeric_limits<double>::infinity();
      t_max[k] = std::numeric_limits<double>::infinity();
    }
  }
  // Walk voxels whose entry parameter is within [t0, t1]; the last one holds the ray's end point (the hit
  // voxel when the hit is within the coverage range, else the point where coverage stops).
  (void)hit;
  const double t_end = t1;
  while (true) {
    mark(index(cell.x(), cell.y(), cell.z()));
    int k = 0;
    if (t_max[1] < t_max[k]) k = 1;
    if (t_max[2] < t_max[k]) k = 2;
    if (t_max[k] > t_end) break;
    cell[k] += step[k];
    if (cell[k] < 0 || cell[k] >= dims_[k]) break;
    t_max[k] += t_delta[k];
  }
}

}  // namespace muitare::sim
