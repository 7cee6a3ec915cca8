#include "server/merge/free_space_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "server/registration/voxel_downsample.hpp"

namespace muitare::server::merge {

namespace {

// 21 bits per axis (offset binary): +-2^20 voxels, i.e. +-524 km at 0.5 m; outside is dropped.
bool voxel_key(const Eigen::Vector3d& p, double inv_voxel, uint64_t* key) {
  constexpr int64_t kHalf = int64_t{1} << 20;
  uint64_t k = 0;
  for (int d = 0; d < 3; ++d) {
    const double c = std::floor(p[d] * inv_voxel);
    if (!(c > -kHalf && c < kHalf - 1)) return false;
    k = (k << 21) | static_cast<uint64_t>(static_cast<int64_t>(c) + kHalf);
  }
  *key = k;
  return true;
}

bool in_band(const Eigen::Vector3f& q, const FreeSpaceConfig& cfg) {
  const double r2 = q.squaredNorm();
  return q.allFinite() && r2 <= cfg.max_range_m * cfg.max_range_m && q.z() >= cfg.min_height_m && q.z() <= cfg.max_height_m;
}

// A scan's points at the height of vertical structure and within range (sensor frame).
std::vector<Eigen::Vector3f> band_of(const ScanRef& s, const FreeSpaceConfig& cfg) {
  std::vector<Eigen::Vector3f> band;
  for (const auto& q : *s.points_S) {
    if (in_band(q, cfg)) band.push_back(q);
  }
  return band;
}

std::vector<ScanRef> strided(const std::vector<ScanRef>& scans, int max_scans) {
  if (max_scans <= 0 || scans.size() <= static_cast<size_t>(max_scans)) return scans;
  std::vector<ScanRef> out;
  const size_t n = scans.size(), m = static_cast<size_t>(max_scans);
  for (size_t k = 0; k < m; ++k) out.push_back(scans[k * (n - 1) / (m - 1)]);
  return out;
}

void sort_unique(std::vector<uint64_t>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

bool contains(const std::vector<uint64_t>& sorted, uint64_t k) { return std::binary_search(sorted.begin(), sorted.end(), k); }

}  // namespace

FreeSpaceResult check_free_space(const std::vector<ScanRef>& observer, const std::vector<ScanRef>& overlaid,
                                 const Eigen::Isometry3d& T_Aa_Ab, const FreeSpaceConfig& cfg) {
  FreeSpaceResult out;
  if (!(cfg.voxel_m > 0) || !T_Aa_Ab.matrix().allFinite()) return out;
  const double inv = 1.0 / cfg.voxel_m;
  // The overlaid scans' sensor positions in A_a: observing scans far from all of them cannot be compared.
  std::vector<Eigen::Vector3d> centres;
  const auto over = strided(overlaid, cfg.max_scans);
  for (const auto& s : over) {
    if (s.T_A_S != nullptr && s.points_S != nullptr) centres.push_back(T_Aa_Ab * s.T_A_S->translation());
  }
  if (centres.empty()) return out;
  std::vector<ScanRef> near;
  for (const auto& s : observer) {
    if (s.T_A_S == nullptr || s.points_S == nullptr) continue;
    const Eigen::Vector3d p = s.T_A_S->translation();
    for (const auto& c : centres) {
      if ((c - p).norm() <= cfg.neighbourhood_m) {
        near.push_back(s);
        break;
      }
    }
  }
  near = strided(near, cfg.max_scans);
  if (near.empty()) return out;

  // The observer's occupancy: hit voxels, and the voxels its rays crossed before (margin) the hit.
  std::vector<uint64_t> occupied, free;
  for (const auto& s : near) {
    const std::vector<Eigen::Vector3f> band = band_of(s, cfg);
    const Eigen::Vector3d o = s.T_A_S->translation();
    for (const auto& q : band) {
      // Occupancy dilated by one voxel (face neighbours): a small error of T or drift of either odometry
      // must not turn a wall seen by both into a violation; an alias misplaces structure by metres.
      const Eigen::Vector3d p = *s.T_A_S * q.cast<double>();
      for (int n = 0; n < 7; ++n) {
        Eigen::Vector3d d = Eigen::Vector3d::Zero();
        if (n > 0) d[(n - 1) / 2] = (n % 2 == 1 ? 1.0 : -1.0) * cfg.voxel_m;
        uint64_t k = 0;
        if (voxel_key(p + d, inv, &k)) occupied.push_back(k);
      }
    }
    const double step = 0.5 * cfg.voxel_m;
    for (const auto& q : registration::voxel_downsample(band, cfg.ray_voxel_m)) {
      const Eigen::Vector3d hit = *s.T_A_S * q.cast<double>();
      const Eigen::Vector3d dir = hit - o;
      const double len = dir.norm() - cfg.surface_margin_m;
      if (!(len > 0)) continue;
      const Eigen::Vector3d u = dir / dir.norm();
      for (double t = step; t < len; t += step) {
        uint64_t k = 0;
        if (voxel_key(o + t * u, inv, &k)) free.push_back(k);
      }
    }
  }
  sort_unique(occupied);
  sort_unique(free);

  for (const auto& s : over) {
    if (s.T_A_S == nullptr || s.points_S == nullptr) continue;
    const Eigen::Isometry3d T_Aa_S = T_Aa_Ab * *s.T_A_S;
    for (const auto& q : registration::voxel_downsample(band_of(s, cfg), cfg.voxel_m)) {
      uint64_t k = 0;
      if (!voxel_key(T_Aa_S * q.cast<double>(), inv, &k)) continue;
      if (contains(occupied, k)) {
        ++out.observed;
        ++out.supported;
      } else if (contains(free, k)) {
        ++out.observed;
        ++out.violations;
      }
    }
  }
  return out;
}

FreeSpaceResult check_free_space_both(const std::vector<ScanRef>& a, const std::vector<ScanRef>& b,
                                      const Eigen::Isometry3d& T_Aa_Ab, const FreeSpaceConfig& config) {
  const FreeSpaceResult ab = check_free_space(a, b, T_Aa_Ab, config);
  const FreeSpaceResult ba = check_free_space(b, a, T_Aa_Ab.inverse(), config);
  return FreeSpaceResult{ab.observed + ba.observed, ab.supported + ba.supported, ab.violations + ba.violations};
}

}  // namespace muitare::server::merge
