// Point-to-plane ICP with a Cauchy robust kernel (Gauss-Newton on SE(3), Eigen + nanoflann).
// Pure core: clouds and an initial guess in, a result struct out. Frames: source points are given in the
// source frame, target points in the target frame; the result maps source into target.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <vector>

namespace muitare::server::registration {

struct IcpConfig {
  int max_iterations = 50;
  double max_correspondence_m = 1.0;   // pairs farther apart are ignored
  double kernel_scale_m = 0.1;         // Cauchy kernel width on the point-to-plane residual
  int normal_neighbors = 10;           // k of the target normal estimate (PCA)
  double convergence_translation_m = 1e-3;  // stop when an update moves less than this ...
  double convergence_rotation_rad = 1e-4;   // ... and rotates less than this (0.006 deg)
  double inlier_distance_m = 0.3;      // a source point is an inlier when its nearest target is closer
  int min_correspondences = 20;        // fewer valid pairs: not converged
  // Speed: while the updates are large, iterate on an evenly strided subset of about this many source
  // points (the nearest-neighbour search dominates the cost); the last iterations, the convergence test
  // and the quality figures always use every point. 0 = always every point.
  int coarse_source_points = 1500;
  double coarse_until_factor = 10.0;  // back to every point once an update is below this x the thresholds
};

struct IcpResult {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  bool converged = false;
  int iterations = 0;
  double inlier_ratio = 0;  // fraction of source points within inlier_distance_m of the target after alignment
  double fitness = 0;       // RMS point-to-point distance of the inliers, metres (lower is better)
  // Gauss-Newton information (J^T W J) of the final alignment, order (rotation xyz, translation xyz), for a
  // pose-graph edge. Zero when not converged.
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();
};

// A target prepared once (k-d tree and normals) and aligned against many times.
class IcpTarget {
 public:
  IcpTarget(std::vector<Eigen::Vector3f> points, int normal_neighbors);
  ~IcpTarget();
  IcpTarget(IcpTarget&&) noexcept;
  IcpTarget& operator=(IcpTarget&&) noexcept;

  size_t size() const;
  const std::vector<Eigen::Vector3f>& points() const;
  const std::vector<Eigen::Vector3f>& normals() const;  // zero where the neighbourhood is degenerate
  // Nearest target point to q: index and squared distance; false when the target is empty.
  bool nearest(const Eigen::Vector3f& q, size_t* index, float* sq_distance) const;

 private:
  struct Tree;
  std::vector<Eigen::Vector3f> points_;
  std::vector<Eigen::Vector3f> normals_;
  std::unique_ptr<Tree> tree_;
};

// Aligns source to target from T_init (source into target). Non-finite source points are skipped. Empty
// or degenerate input gives converged = false, never throws.
IcpResult align_point_to_plane(const std::vector<Eigen::Vector3f>& source, const IcpTarget& target,
                               const Eigen::Isometry3d& T_init_target_source, const IcpConfig& config);
IcpResult align_point_to_plane(const std::vector<Eigen::Vector3f>& source,
                               const std::vector<Eigen::Vector3f>& target,
                               const Eigen::Isometry3d& T_init_target_source, const IcpConfig& config);

// Coarse-to-fine: per stage a voxel size and a correspondence distance; the last stage's result is
// returned (with the iterations of all stages summed).
struct IcpStage {
  double voxel_m = 0.5;
  double max_correspondence_m = 1.0;
};
// The default schedule: 4x, 2x and 1x the final voxel, correspondence distance twice the stage's voxel.
// On the real lidar pair a final voxel of 0.1 m gives the best accuracy (docs/merge.md).
std::vector<IcpStage> coarse_to_fine_stages(double final_voxel_m);
IcpResult align_coarse_to_fine(const std::vector<Eigen::Vector3f>& source,
                               const std::vector<Eigen::Vector3f>& target,
                               const Eigen::Isometry3d& T_init_target_source, const std::vector<IcpStage>& stages,
                               IcpConfig config);

}  // namespace muitare::server::registration
