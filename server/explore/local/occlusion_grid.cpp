#include "server/explore/local/occlusion_grid.hpp"

#include <algorithm>
#include <cmath>

namespace muitare::explore {

namespace {
constexpr float kHeightMargin = 0.25f;
}

OcclusionGrid::OcclusionGrid(const Eigen::Vector3f& min_corner, const Eigen::Vector3f& max_corner, float res)
    : min_((min_corner / res).array().floor().matrix() * res), res_(res) {
  // The corner is aligned to the voxel grid, so each grid cell holds exactly the voxels it overlaps.
  const Eigen::Vector3f ext = (max_corner - min_) / res;
  nx_ = std::max(1, static_cast<int>(std::ceil(ext.x())));
  ny_ = std::max(1, static_cast<int>(std::ceil(ext.y())));
  nz_ = std::max(1, static_cast<int>(std::ceil(ext.z())));
  lo_.assign(static_cast<size_t>(nx_) * ny_ * nz_, 1e30f);
  hi_.assign(lo_.size(), -1e30f);
}

int OcclusionGrid::index(const Eigen::Vector3f& p) const {
  const Eigen::Vector3f q = (p - min_) / res_;
  const int x = static_cast<int>(std::floor(q.x())), y = static_cast<int>(std::floor(q.y())),
            z = static_cast<int>(std::floor(q.z()));
  if (x < 0 || y < 0 || z < 0 || x >= nx_ || y >= ny_ || z >= nz_) return -1;
  return (z * ny_ + y) * nx_ + x;
}

void OcclusionGrid::add_obstacle(const Eigen::Vector3f& p, float z_min, float z_max) {
  const int i = index(p);
  if (i < 0) return;
  lo_[i] = std::min(lo_[i], z_min);
  hi_[i] = std::max(hi_[i], z_max);
}

bool OcclusionGrid::blocked_at(const Eigen::Vector3f& p) const {
  const int i = index(p);
  return i >= 0 && p.z() >= lo_[i] - kHeightMargin && p.z() <= hi_[i] + kHeightMargin;
}

bool OcclusionGrid::line_of_sight(const Eigen::Vector3f& from, const Eigen::Vector3f& to, float skip_start,
                                  float skip_end) const {
  const Eigen::Vector3f d = to - from;
  const float len = d.norm();
  if (len <= skip_start + skip_end) return true;
  const Eigen::Vector3f dir = d / len;
  const float step = 0.5f * res_;
  for (float t = skip_start; t < len - skip_end; t += step) {
    if (blocked_at(from + t * dir)) return false;
  }
  return true;
}

}  // namespace muitare::explore
