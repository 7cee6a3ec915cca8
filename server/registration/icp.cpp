#include "server/registration/icp.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <nanoflann.hpp>

#include "server/registration/voxel_downsample.hpp"

namespace muitare::server::registration {

namespace {

// nanoflann 1.4 dataset adaptor over a vector of points.
struct CloudAdaptor {
  const std::vector<Eigen::Vector3f>* pts = nullptr;
  size_t kdtree_get_point_count() const { return pts->size(); }
  float kdtree_get_pt(size_t i, size_t dim) const { return (*pts)[i][static_cast<int>(dim)]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};

using KdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor>, CloudAdaptor, 3, size_t>;

// exp map of se(3) with the (rotation, translation) split used here: T = [exp(w) | t].
Eigen::Isometry3d exp_update(const Eigen::Matrix<double, 6, 1>& d) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d w = d.head<3>();
  const double angle = w.norm();
  if (angle > 1e-12) T.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  T.translation() = d.tail<3>();
  return T;
}

}  // namespace

struct IcpTarget::Tree {
  CloudAdaptor adaptor;
  KdTree index;
  explicit Tree(const std::vector<Eigen::Vector3f>* pts)
      : adaptor{pts}, index(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {
    index.buildIndex();
  }
};

IcpTarget::IcpTarget(std::vector<Eigen::Vector3f> points, int normal_neighbors) {
  points_.reserve(points.size());
  for (const auto& p : points) {
    if (p.allFinite()) points_.push_back(p);
  }
  normals_.assign(points_.size(), Eigen::Vector3f::Zero());
  if (points_.empty()) return;
  tree_ = std::make_unique<Tree>(&points_);
  const size_t k = static_cast<size_t>(std::clamp(normal_neighbors, 3, 64));
  std::vector<size_t> idx(k);
  std::vector<float> d2(k);
  for (size_t i = 0; i < points_.size(); ++i) {
    const size_t n = tree_->index.knnSearch(points_[i].data(), k, idx.data(), d2.data());
    if (n < 3) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (size_t j = 0; j < n; ++j) mean += points_[idx[j]].cast<double>();
    mean /= static_cast<double>(n);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (size_t j = 0; j < n; ++j) {
      const Eigen::Vector3d c = points_[idx[j]].cast<double>() - mean;
      cov += c * c.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(cov);
    const Eigen::Vector3d ev = es.eigenvalues();  // ascending
    // A plane needs a clearly smallest direction; lines and single points give no normal.
    if (!(ev(1) > 0) || ev(0) > 0.3 * ev(1)) continue;
    normals_[i] = es.eigenvectors().col(0).normalized().cast<float>();
  }
}

IcpTarget::~IcpTarget() = default;
IcpTarget::IcpTarget(IcpTarget&&) noexcept = default;
IcpTarget& IcpTarget::operator=(IcpTarget&&) noexcept = default;

size_t IcpTarget::size() const { return points_.size(); }
const std::vector<Eigen::Vector3f>& IcpTarget::points() const { return points_; }
const std::vector<Eigen::Vector3f>& IcpTarget::normals() const { return normals_; }

bool IcpTarget::nearest(const Eigen::Vector3f& q, size_t* index, float* sq_distance) const {
  if (!tree_) return false;
  return tree_->index.knnSearch(q.data(), 1, index, sq_distance) == 1;
}

IcpResult align_point_to_plane(const std::vector<Eigen::Vector3f>& source, const IcpTarget& target,
                               const Eigen::Isometry3d& T_init, const IcpConfig& config) {
  IcpResult result;
  result.T_target_source = T_init;
  if (target.size() < 3 || source.empty() || !T_init.matrix().allFinite()) return result;
  std::vector<Eigen::Vector3d> src;
  src.reserve(source.size());
  for (const auto& p : source) {
    if (p.allFinite()) src.push_back(p.cast<double>());
  }
  if (src.empty()) return result;

  const double max_d2 = config.max_correspondence_m * config.max_correspondence_m;
  const double inlier_d2 = config.inlier_distance_m * config.inlier_distance_m;
  // Quality of the alignment, measured during the last iteration (the update that followed was below
  // the convergence thresholds, so a separate pass would change nothing but cost one more search).
  size_t inliers = 0;
  double sq_sum = 0;
  const double k2 = config.kernel_scale_m * config.kernel_scale_m;
  Eigen::Isometry3d T = T_init;
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  bool converged = false;
  const size_t coarse_stride =
      config.coarse_source_points > 0 ? std::max<size_t>(1, src.size() / static_cast<size_t>(config.coarse_source_points)) : 1;
  bool coarse = coarse_stride > 1;
  int it = 0;
  for (; it < config.max_iterations; ++it) {
    H.setZero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    int pairs = 0;
    inliers = 0;
    sq_sum = 0;
    const size_t stride = coarse ? coarse_stride : 1;
    for (size_t k = 0; k < src.size(); k += stride) {
      const Eigen::Vector3d& p = src[k];
      const Eigen::Vector3d q = T * p;
      size_t j = 0;
      float d2 = 0;
      if (!target.nearest(q.cast<float>(), &j, &d2)) continue;
      if (d2 <= inlier_d2) {
        ++inliers;
        sq_sum += d2;
      }
      if (d2 > max_d2) continue;
      const Eigen::Vector3d n = target.normals()[j].cast<double>();
      if (n.squaredNorm() < 0.5) continue;
      const double r = n.dot(q - target.points()[j].cast<double>());
      const double w = 1.0 / (1.0 + r * r / k2);  // Cauchy kernel (IRLS weight)
      Eigen::Matrix<double, 6, 1> J;
      J.head<3>() = q.cross(n);  // d r / d(rotation), left perturbation
      J.tail<3>() = n;
      H.noalias() += w * J * J.transpose();
      b.noalias() += w * J * r;
      ++pairs;
    }
    if (pairs < config.min_correspondences && coarse) {  // too few in the subset: decide on every point
      coarse = false;
      continue;
    }
    if (pairs < config.min_correspondences) {
      result.iterations = it;
      return result;
    }
    // Small Levenberg damping keeps degenerate directions (long corridors, flat floors) bounded.
    const Eigen::Matrix<double, 6, 6> A = H + 1e-6 * H.diagonal().maxCoeff() * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, 6, 1> d = A.ldlt().solve(-b);
    if (!d.allFinite()) {
      result.iterations = it;
      return result;
    }
    T = exp_update(d) * T;
    if (coarse) {
      const double f = config.coarse_until_factor;
      if (d.head<3>().norm() < f * config.convergence_rotation_rad && d.tail<3>().norm() < f * config.convergence_translation_m) {
        coarse = false;
      }
      continue;
    }
    if (d.head<3>().norm() < config.convergence_rotation_rad && d.tail<3>().norm() < config.convergence_translation_m) {
      converged = true;
      ++it;
      break;
    }
  }
  if (!converged) {  // no final small step: measure at the returned transform
    inliers = 0;
    sq_sum = 0;
    for (const auto& p : src) {
      size_t j = 0;
      float d2 = 0;
      if (target.nearest((T * p).cast<float>(), &j, &d2) && d2 <= inlier_d2) {
        ++inliers;
        sq_sum += d2;
      }
    }
  }
  result.T_target_source = T;
  result.iterations = it;
  result.converged = converged && T.matrix().allFinite();
  result.inlier_ratio = static_cast<double>(inliers) / static_cast<double>(src.size());
  result.fitness = inliers > 0 ? std::sqrt(sq_sum / static_cast<double>(inliers)) : 0.0;
  if (result.converged) result.information = H;
  return result;
}

IcpResult align_point_to_plane(const std::vector<Eigen::Vector3f>& source, const std::vector<Eigen::Vector3f>& target,
                               const Eigen::Isometry3d& T_init, const IcpConfig& config) {
  const IcpTarget prepared(target, config.normal_neighbors);
  return align_point_to_plane(source, prepared, T_init, config);
}

std::vector<IcpStage> coarse_to_fine_stages(double v) {
  return {{4 * v, 8 * v}, {2 * v, 4 * v}, {v, 2 * v}};
}

IcpResult align_coarse_to_fine(const std::vector<Eigen::Vector3f>& source, const std::vector<Eigen::Vector3f>& target,
                               const Eigen::Isometry3d& T_init, const std::vector<IcpStage>& stages,
                               IcpConfig config) {
  IcpResult result;
  result.T_target_source = T_init;
  int total_iterations = 0;
  for (const auto& stage : stages) {
    config.max_correspondence_m = stage.max_correspondence_m;
    const auto src = voxel_downsample(source, stage.voxel_m);
    const auto tgt = voxel_downsample(target, stage.voxel_m);
    result = align_point_to_plane(src, tgt, result.T_target_source, config);
    total_iterations += result.iterations;
    if (!result.converged) break;
  }
  result.iterations = total_iterations;
  return result;
}

}  // namespace muitare::server::registration
