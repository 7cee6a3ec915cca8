// The streamed voxel downsampler against a simple reference (std::map over voxel keys, double sums),
// on seeded random clouds; crop reasons; point budget and adaptive coarsening; hostile input.
#include "firmware/core/scan/voxel_downsampler.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <tuple>
#include <vector>

namespace muitare::firmware {
namespace {

struct RefResult {
  int level = 0;
  std::vector<Vec3f> centroids;
  uint32_t kept = 0;
};

bool ref_keep(const ScanFilterConfig& c, const LidarPoint& p) {
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return false;
  const float r2 = p.x * p.x + p.y * p.y + p.z * p.z;
  if (r2 < c.min_range_m * c.min_range_m || r2 > c.max_range_m * c.max_range_m) return false;
  if (p.z < c.min_z_m || p.z > c.max_z_m) return false;
  const bool in_box = p.x >= c.self_box_min.x && p.x <= c.self_box_max.x && p.y >= c.self_box_min.y &&
                      p.y <= c.self_box_max.y && p.z >= c.self_box_min.z && p.z <= c.self_box_max.z;
  return !in_box;
}

// Voxelizes the kept points at the smallest level whose voxel count fits the budget.
RefResult reference(const ScanFilterConfig& c, const std::vector<LidarPoint>& pts) {
  const float inv = 1.0f / c.leaf_size_m;
  for (int level = 0;; ++level) {
    std::map<std::tuple<long, long, long>, std::array<double, 4>> grid;
    RefResult r;
    r.level = level;
    // Grid definition (voxel_downsampler.cpp): cell = trunc(p / leaf + 1024) - 1024, in float.
    const auto cell = [&](float v) {
      const long c = static_cast<long>(std::floor(static_cast<double>(v * inv + 1024.0f))) - 1024;
      return c >> level;  // floor division by 2^level
    };
    for (const LidarPoint& p : pts) {
      if (!ref_keep(c, p)) continue;
      ++r.kept;
      const auto key = std::make_tuple(cell(p.x), cell(p.y), cell(p.z));
      auto& a = grid[key];
      a[0] += p.x;
      a[1] += p.y;
      a[2] += p.z;
      a[3] += 1;
    }
    if (grid.size() <= c.point_budget || level == config::kMaxCoarsenLevels) {
      for (const auto& [k, a] : grid)
        r.centroids.push_back(Vec3f{static_cast<float>(a[0] / a[3]), static_cast<float>(a[1] / a[3]),
                                    static_cast<float>(a[2] / a[3])});
      return r;
    }
  }
}

std::vector<LidarPoint> random_cloud(uint32_t seed, size_t n, float extent) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-extent, extent);
  std::uniform_real_distribution<float> uz(-2.5f, 2.5f);
  std::vector<LidarPoint> pts(n);
  for (auto& p : pts) {
    p.x = u(rng);
    p.y = u(rng);
    p.z = uz(rng);
  }
  return pts;
}

bool less(const Vec3f& a, const Vec3f& b) {
  return std::tie(a.x, a.y, a.z) < std::tie(b.x, b.y, b.z);
}

void expect_matches_reference(const ScanFilterConfig& cfg, const std::vector<LidarPoint>& pts, size_t chunk) {
  static VoxelDownsampler ds;  // 30 KiB of members: keep it off the stack
  ASSERT_EQ(ds.configure(cfg), Status::kOk);
  ScanCounters c;
  ds.begin_scan();
  for (size_t i = 0; i < pts.size(); i += chunk) ds.add(pts.data() + i, std::min(chunk, pts.size() - i), c);
  const RefResult ref = reference(cfg, pts);
  EXPECT_EQ(c.accepted, ref.kept);
  EXPECT_EQ(ds.level(), ref.level);
  std::vector<Vec3f> got(ds.voxel_count());
  ASSERT_EQ(ds.centroids(got.data(), got.size()), ref.centroids.size());
  std::vector<Vec3f> want = ref.centroids;
  // Match by nearest after sorting; centroids of distinct voxels are far apart relative to 1e-4.
  std::sort(got.begin(), got.end(), less);
  std::sort(want.begin(), want.end(), less);
  float worst = 0;
  for (size_t i = 0; i < got.size(); ++i)
    worst = std::max({worst, std::fabs(got[i].x - want[i].x), std::fabs(got[i].y - want[i].y),
                      std::fabs(got[i].z - want[i].z)});
  EXPECT_LT(worst, 2e-4f);
}

TEST(VoxelDownsampler, EqualsReferenceOnRandomCloudsWithoutCoarsening) {
  ScanFilterConfig cfg;
  cfg.leaf_size_m = 0.5f;
  cfg.point_budget = 1024;
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE(seed);
    expect_matches_reference(cfg, random_cloud(seed, 3000, 4.0f), 256);
  }
}

TEST(VoxelDownsampler, EqualsReferenceWhenTheBudgetForcesCoarsening) {
  ScanFilterConfig cfg;
  cfg.leaf_size_m = 0.1f;
  cfg.point_budget = 300;
  for (uint32_t seed = 10; seed <= 14; ++seed) {
    SCOPED_TRACE(seed);
    expect_matches_reference(cfg, random_cloud(seed, 20000, 30.0f), 100 + seed);
  }
}

TEST(VoxelDownsampler, ChunkingDoesNotChangeTheResult) {
  ScanFilterConfig cfg;
  cfg.point_budget = 200;
  const auto pts = random_cloud(7, 5000, 20.0f);
  static VoxelDownsampler a, b;
  ASSERT_EQ(a.configure(cfg), Status::kOk);
  ASSERT_EQ(b.configure(cfg), Status::kOk);
  ScanCounters ca, cb;
  a.add(pts.data(), pts.size(), ca);
  for (size_t i = 0; i < pts.size(); i += 7) b.add(pts.data() + i, std::min<size_t>(7, pts.size() - i), cb);
  ASSERT_EQ(a.voxel_count(), b.voxel_count());
  for (size_t i = 0; i < a.voxel_count(); ++i) {
    EXPECT_EQ(a.centroid(i).x, b.centroid(i).x);
    EXPECT_EQ(a.centroid(i).y, b.centroid(i).y);
    EXPECT_EQ(a.centroid(i).z, b.centroid(i).z);
  }
}

TEST(VoxelDownsampler, RespectsThePointBudget) {
  for (uint16_t budget : {1, 10, 100, 1024}) {
    SCOPED_TRACE(budget);
    ScanFilterConfig cfg;
    cfg.leaf_size_m = 0.05f;
    cfg.max_range_m = 45.0f;  // 45 m / 5 cm = 900 cells per axis fits the key
    cfg.point_budget = budget;
    static VoxelDownsampler ds;
    ASSERT_EQ(ds.configure(cfg), Status::kOk);
    ScanCounters c;
    const auto pts = random_cloud(budget, 30000, 45.0f);
    ds.add(pts.data(), pts.size(), c);
    EXPECT_LE(ds.voxel_count(), budget);
    EXPECT_EQ(c.points_in, c.accepted + c.dropped_non_finite + c.dropped_too_near + c.dropped_too_far +
                               c.dropped_height + c.dropped_self_hit + c.dropped_budget + c.dropped_out_of_order);
    if (budget >= 100) {
      EXPECT_EQ(c.dropped_budget, 0u) << "coarsening, not truncation, keeps the scan";
      EXPECT_GT(ds.voxel_count(), budget / 8u) << "coarsened no more than needed";
    }
  }
}

TEST(VoxelDownsampler, CountsEveryDropReason) {
  ScanFilterConfig cfg;  // min 0.5, max 60, z [-3, 3], self box x[-0.6,0.3] y[-0.4,0.4] z[-1,0.2]
  static VoxelDownsampler ds;
  ASSERT_EQ(ds.configure(cfg), Status::kOk);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const LidarPoint pts[] = {
      {nan, 1, 1, 0, 0, 0}, {1, inf, 1, 0, 0, 0}, {1, 1, -inf, 0, 0, 0},  // non-finite
      {0.1f, 0.1f, 0.1f, 0, 0, 0},                                      // too near
      {70, 0, 0, 0, 0, 0},                                              // too far
      {5, 0, 3.5f, 0, 0, 0},                                            // height
      {-0.5f, 0.3f, -0.5f, 0, 0, 0},                                    // self hit (r = 0.77 m)
      {5, 5, 0, 0, 0, 0},                                               // kept
  };
  ScanCounters c;
  ds.add(pts, sizeof pts / sizeof pts[0], c);
  EXPECT_EQ(c.points_in, 8u);
  EXPECT_EQ(c.dropped_non_finite, 3u);
  EXPECT_EQ(c.dropped_too_near, 1u);
  EXPECT_EQ(c.dropped_too_far, 1u);
  EXPECT_EQ(c.dropped_height, 1u);
  EXPECT_EQ(c.dropped_self_hit, 1u);
  EXPECT_EQ(c.accepted, 1u);
  EXPECT_EQ(ds.voxel_count(), 1u);
}

TEST(VoxelDownsampler, RefusesConfigurationsWhoseKeysWouldAlias) {
  VoxelDownsampler* ds = new VoxelDownsampler;  // heap in the test only
  ScanFilterConfig cfg;
  cfg.leaf_size_m = 0.01f;  // 60 m / 1 cm = 6000 cells > 1023
  EXPECT_EQ(ds->configure(cfg), Status::kInvalidArgument);
  cfg = ScanFilterConfig{};
  cfg.leaf_size_m = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(ds->configure(cfg), Status::kInvalidArgument);
  cfg = ScanFilterConfig{};
  cfg.point_budget = 0;
  EXPECT_EQ(ds->configure(cfg), Status::kInvalidArgument);
  cfg.point_budget = config::kMaxKeyframePoints + 1;
  EXPECT_EQ(ds->configure(cfg), Status::kInvalidArgument);
  delete ds;
}

TEST(VoxelDownsampler, HostileBitPatternsNeverCrashAndAreAllCounted) {
  ScanFilterConfig cfg;
  cfg.point_budget = 64;
  static VoxelDownsampler ds;
  ASSERT_EQ(ds.configure(cfg), Status::kOk);
  std::mt19937 rng(99);
  std::vector<LidarPoint> pts(20000);
  for (auto& p : pts) {
    const uint32_t b[3] = {static_cast<uint32_t>(rng()), static_cast<uint32_t>(rng()), static_cast<uint32_t>(rng())};
    std::memcpy(&p.x, &b[0], 4);
    std::memcpy(&p.y, &b[1], 4);
    std::memcpy(&p.z, &b[2], 4);
  }
  ScanCounters c;
  ds.add(pts.data(), pts.size(), c);
  EXPECT_EQ(c.points_in, c.accepted + c.dropped_non_finite + c.dropped_too_near + c.dropped_too_far +
                             c.dropped_height + c.dropped_self_hit + c.dropped_budget);
  EXPECT_GT(c.dropped_non_finite, 0u);
  EXPECT_LE(ds.voxel_count(), 64u);
}

}  // namespace
}  // namespace muitare::firmware
