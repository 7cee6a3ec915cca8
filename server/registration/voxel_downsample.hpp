// Voxel-grid downsampling to one centroid per voxel, by sorting packed 64-bit voxel keys (no hash map),
// as small_gicp does. Coordinates range: |x|, |y|, |z| < 2^20 voxels (e.g. +-104 km at 0.1 m); points
// outside that range and non-finite points are dropped.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace muitare::server::registration {

std::vector<Eigen::Vector3f> voxel_downsample(const std::vector<Eigen::Vector3f>& points, double voxel_m);

}  // namespace muitare::server::registration
