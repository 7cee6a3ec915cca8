#include "server/registration/voxel_downsample.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

namespace muitare::server::registration {

namespace {
constexpr int64_t kHalfRange = int64_t{1} << 20;  // 21 bits per axis
constexpr uint64_t kMask = (uint64_t{1} << 21) - 1;
}  // namespace

std::vector<Eigen::Vector3f> voxel_downsample(const std::vector<Eigen::Vector3f>& points, double voxel_m) {
  std::vector<Eigen::Vector3f> out;
  if (!(voxel_m > 0) || !std::isfinite(voxel_m)) {
    for (const auto& p : points) {
      if (p.allFinite()) out.push_back(p);
    }
    return out;
  }
  const double inv = 1.0 / voxel_m;
  std::vector<std::pair<uint64_t, uint32_t>> keyed;
  keyed.reserve(points.size());
  for (uint32_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    if (!p.allFinite()) continue;
    uint64_t key = 0;
    bool in_range = true;
    for (int a = 0; a < 3; ++a) {
      const double c = std::floor(static_cast<double>(p[a]) * inv);
      if (!(c > -kHalfRange && c < kHalfRange)) {
        in_range = false;
        break;
      }
      key |= (static_cast<uint64_t>(static_cast<int64_t>(c) + kHalfRange) & kMask) << (21 * a);
    }
    if (in_range) keyed.emplace_back(key, i);
  }
  std::sort(keyed.begin(), keyed.end());
  for (size_t b = 0; b < keyed.size();) {
    size_t e = b;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    while (e < keyed.size() && keyed[e].first == keyed[b].first) {
      sum += points[keyed[e].second].cast<double>();
      ++e;
    }
    out.push_back((sum / static_cast<double>(e - b)).cast<float>());
    b = e;
  }
  return out;
}

}  // namespace muitare::server::registration
