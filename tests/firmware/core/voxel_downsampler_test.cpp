// The streamed voxel downsampler: exact against a simple reference (std::map over voxel keys, double
// sums) while the budget is not reached; with gradual coarsening, the budget used (>= 3/4) on dense
// synthetic VLP-16 scans at 360 / 900 / 1800 columns and the stated bound against the exact
// voxelization at the final leaf; crop reasons; determinism; hostile input.
#include "firmware/core/scan/voxel_downsampler.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <tuple>
#include <vector>

namespace muitare::firmware {
namespace {

using Cell = std::tuple<long, long, long>;

bool ref_keep(const ScanFilterConfig& c, const LidarPoint& p) {
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return false;
  const float r2 = p.x * p.x + p.y * p.y + p.z * p.z;
  if (r2 < c.min_range_m * c.min_range_m || r2 > c.max_range_m * c.max_range_m) return false;
  if (p.z < c.min_z_m || p.z > c.max_z_m) return false;
  const bool in_box = p.x >= c.self_box_min.x && p.x <= c.self_box_max.x && p.y >= c.self_box_min.y &&
                      p.y <= c.self_box_max.y && p.z >= c.self_box_min.z && p.z <= c.self_box_max.z;
  return !in_box;
}

// Grid definition (voxel_downsampler.cpp): cell = trunc(p / leaf + 1024) - 1024, in float.
long cell_of(float v, float inv) { return static_cast<long>(std::floor(static_cast<double>(v * inv + 1024.0f))) - 1024; }
Cell cell3(const Vec3f& p, float inv) { return {cell_of(p.x, inv), cell_of(p.y, inv), cell_of(p.z, inv)}; }

// The exact voxelization of the kept points at the leaf 1 / inv: centroids per cell.
std::map<Cell, Vec3f> voxelize(const ScanFilterConfig& c, const std::vector<LidarPoint>& pts, float inv) {
  std::map<Cell, std::array<double, 4>> grid;
  for (const LidarPoint& p : pts) {
    if (!ref_keep(c, p)) continue;
    auto& a = grid[cell3(Vec3f{p.x, p.y, p.z}, inv)];
    a[0] += p.x;
    a[1] += p.y;
    a[2] += p.z;
    a[3] += 1;
  }
  std::map<Cell, Vec3f> out;
  for (const auto& [k, a] : grid)
    out[k] = Vec3f{static_cast<float>(a[0] / a[3]), static_cast<float>(a[1] / a[3]), static_cast<float>(a[2] / a[3])};
  return out;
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

// A synthetic VLP-16 scan (16 rings from -15 to +15 degrees, `columns` azimuths, azimuth-major as the
// sensor delivers them, 1 cm noise) ray-cast from (px, py, 0) into vertical cylinders (pillars, trees),
// an optional box room with a ceiling, and the ground 0.8 m below the sensor.
struct Pillar {
  float x, y, r, top;
};
struct Scene {
  std::vector<Pillar> pillars;
  bool room = false;  // walls x in [-15, 25], y in [-16, 14], ceiling at 6 m
};
Scene hall() {
  Scene s;
  s.room = true;
  for (int i = 0; i < 20; ++i) s.pillars.push_back({-10.0f + 5.0f * static_cast<float>(i % 5), -10.0f + 6.0f * static_cast<float>(i / 5), 0.3f, 6.0f});
  return s;
}
Scene campus(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-50, 50), ur(0.15f, 3.0f), uh(2, 12);
  Scene s;
  for (int i = 0; i < 80; ++i) s.pillars.push_back({u(rng), u(rng), ur(rng), uh(rng)});
  return s;
}
std::vector<LidarPoint> vlp16_scan(const Scene& s, int columns, float px, float py, float yaw, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  std::vector<LidarPoint> pts;
  constexpr float kGround = -0.8f, kPi = 3.14159265f;
  for (int a = 0; a < columns; ++a) {
    const float az = yaw + 2.0f * kPi * static_cast<float>(a) / static_cast<float>(columns);
    const float c = std::cos(az), sn = std::sin(az);
    float dh = 1e9f, top = 1e9f;  // horizontal distance to the first vertical surface, its top
    if (s.room)
      dh = std::fmin(c > 0 ? (25.0f - px) / c : (c < 0 ? (-15.0f - px) / c : 1e9f),
                     sn > 0 ? (14.0f - py) / sn : (sn < 0 ? (-16.0f - py) / sn : 1e9f)),
      top = 6.0f;
    for (const Pillar& q : s.pillars) {
      const float ox = px - q.x, oy = py - q.y, b = ox * c + oy * sn, disc = b * b - (ox * ox + oy * oy - q.r * q.r);
      if (disc < 0) continue;
      const float t = -b - std::sqrt(disc);
      if (t > 0 && t < dh) dh = t, top = q.top;
    }
    for (int ring = 0; ring < 16; ++ring) {
      const float te = std::tan((-15.0f + 2.0f * static_cast<float>(ring)) * kPi / 180.0f);
      float d = 1e9f, z = 0;
      if (dh < 1e8f && dh * te < top && dh * te > kGround)
        d = dh, z = dh * te;
      else if (te < 0)
        d = kGround / te, z = kGround;
      else if (s.room)
        d = 6.0f / te, z = 6.0f;
      if (d > 100.0f) continue;  // no return
      LidarPoint p;
      p.x = d * c + noise(rng);
      p.y = d * sn + noise(rng);
      p.z = z + noise(rng);
      p.ring = static_cast<uint8_t>(ring);
      pts.push_back(p);
    }
  }
  return pts;
}

void run_scan(VoxelDownsampler& ds, const std::vector<LidarPoint>& pts, ScanCounters& c, size_t chunk = 256) {
  ds.begin_scan();
  for (size_t i = 0; i < pts.size(); i += chunk) ds.add(pts.data() + i, std::min(chunk, pts.size() - i), c);
}

std::vector<Vec3f> output(const VoxelDownsampler& ds) {
  std::vector<Vec3f> got(ds.voxel_count());
  EXPECT_EQ(ds.centroids(got.data(), got.size()), got.size());
  return got;
}

float chebyshev(const Vec3f& a, const Vec3f& b) {
  return std::max({std::fabs(a.x - b.x), std::fabs(a.y - b.y), std::fabs(a.z - b.z)});
}

uint32_t all_counted(const ScanCounters& c) {
  return c.accepted + c.dropped_non_finite + c.dropped_too_near + c.dropped_too_far + c.dropped_height +
         c.dropped_self_hit + c.dropped_budget + c.dropped_out_of_order;
}

TEST(VoxelDownsampler, EqualsTheExactVoxelizationWhileTheBudgetIsNotReached) {
  ScanFilterConfig cfg;
  cfg.leaf_size_m = 0.5f;
  cfg.point_budget = 1024;
  static VoxelDownsampler ds;  // 30 KiB of members: keep it off the stack
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE(seed);
    ASSERT_EQ(ds.configure(cfg), Status::kOk);
    const auto pts = random_cloud(seed, 900, 4.0f);  // at most 900 voxels
    ScanCounters c;
    run_scan(ds, pts, c);
    EXPECT_EQ(ds.level(), 0);
    EXPECT_EQ(c.coarsenings, 0u);
    const auto ref = voxelize(cfg, pts, 1.0f / cfg.leaf_size_m);
    ASSERT_EQ(ds.voxel_count(), ref.size());
    EXPECT_EQ(c.accepted, static_cast<uint32_t>(std::count_if(pts.begin(), pts.end(), [&](const LidarPoint& p) { return ref_keep(cfg, p); })));
    for (const Vec3f& p : output(ds)) {
      const auto it = ref.find(cell3(p, 1.0f / cfg.leaf_size_m));
      ASSERT_NE(it, ref.end());
      EXPECT_LT(chebyshev(p, it->second), 1e-4f);
    }
  }
}

// Per scan: the budget used, the bound against the exact voxelization at the final leaf, one output
// point per final cell. Returns the mean nearest distance to the exact centroids, in final leaves.
struct Closeness {
  float mean_nearest_leaves = 0;
  float worst_leaves = 0;
};
Closeness check_against_exact(const ScanFilterConfig& cfg, const VoxelDownsampler& ds, const std::vector<LidarPoint>& pts) {
  const float leaf = ds.leaf_size_m(), inv = 1.0f / leaf;
  const auto ref = voxelize(cfg, pts, inv);
  const auto got = output(ds);
  // At most one output point per final cell (its centroid lies in its own cell; 1e-3 leaf of slack
  // for float sums and the grid's rounding).
  std::set<Cell> cells;
  for (const Vec3f& p : got) cells.insert(cell3(p, inv));
  EXPECT_GE(cells.size() + got.size() / 200, got.size()) << "output points share final cells";
  // Bound: every accepted point is within max_point_offset_m() of its centroid, and within one leaf of
  // its exact centroid, so the two sets are within offset + leaf of each other (both directions).
  const float bound = ds.max_point_offset_m() + leaf;
  std::vector<Vec3f> exact;
  for (const auto& [k, p] : ref) exact.push_back(p);
  Closeness r;
  double sum = 0;
  auto nearest = [](const Vec3f& p, const std::vector<Vec3f>& set) {
    float best = std::numeric_limits<float>::infinity();
    for (const Vec3f& q : set) best = std::min(best, chebyshev(p, q));
    return best;
  };
  for (const Vec3f& p : got) {
    const float d = nearest(p, exact);
    EXPECT_LE(d, bound);
    sum += d;
    r.worst_leaves = std::max(r.worst_leaves, d / leaf);
  }
  for (const Vec3f& q : exact) EXPECT_LE(nearest(q, got), bound);
  r.mean_nearest_leaves = got.empty() ? 0 : static_cast<float>(sum / static_cast<double>(got.size())) / leaf;
  return r;
}

TEST(VoxelDownsampler, UsesThreeQuartersOfTheBudgetOnDenseVlp16Scans) {
  ScanFilterConfig cfg;  // 0.2 m base leaf, 1024 points
  static VoxelDownsampler ds;
  for (int carry = 0; carry < 2; ++carry)
  for (int columns : {360, 900, 1800}) {
    for (int scene = 0; scene < 2; ++scene) {
      SCOPED_TRACE(::testing::Message() << columns << " columns, " << (scene ? "hall" : "campus") << ", carry " << carry);
      ASSERT_EQ(ds.configure(cfg), Status::kOk);
      ds.carry_start_level(carry == 1);
      const Scene s = scene ? hall() : campus(3);
      ScanCounters c;
      int previous_level = -1, underfilled = 0;
      for (int k = 0; k < 8; ++k) {
        const float t = 0.7f * static_cast<float>(k);  // 0.7 m and 0.1 rad per scan
        const auto pts = vlp16_scan(s, columns, -20.0f + t, 3.0f * std::sin(0.2f * t), 0.1f * static_cast<float>(k), k);
        run_scan(ds, pts, c);
        const size_t base_voxels = voxelize(cfg, pts, 1.0f / cfg.leaf_size_m).size();
        ASSERT_GT(base_voxels, cfg.point_budget) << "the scene must be dense for this test";
        EXPECT_LE(ds.voxel_count(), cfg.point_budget);
        // At least 3/4 of the budget; a scan whose scene is more than half an octave sparser than the
        // previous one's starts too coarse (the start level is carried over): at most one such scan
        // per sequence, never below 60 %.
        if (ds.voxel_count() < cfg.point_budget * 3u / 4u) ++underfilled;
        EXPECT_GE(ds.voxel_count(), cfg.point_budget * 3u / 5u) << "scan " << k << " level " << int(ds.level());
        // Smooth: consecutive scans of the slowly changing hall end within 3/8 of an octave.
        if (scene == 1 && previous_level >= 0) {
          EXPECT_LE(std::abs(int(ds.level()) - previous_level), 3) << "scan " << k;
        }
        previous_level = ds.level();
        if (k == 7) {
          const Closeness cl = check_against_exact(cfg, ds, pts);
          EXPECT_LT(cl.mean_nearest_leaves, 0.5f);
        }
      }
      EXPECT_LE(underfilled, carry == 1 && scene == 0 ? 1 : 0);
      EXPECT_EQ(c.dropped_budget, 0u);
      EXPECT_EQ(c.points_in, all_counted(c));
      if (carry == 1) {
        EXPECT_LT(c.coarsenings, 8u * 8u) << "after the first scan, a few re-binning passes per scan";
      }
    }
  }
}

TEST(VoxelDownsampler, UsesThreeQuartersOfSmallerBudgetsToo) {
  static VoxelDownsampler ds;
  for (uint16_t budget : {200, 600}) {
    SCOPED_TRACE(budget);
    ScanFilterConfig cfg;
    cfg.point_budget = budget;
    ASSERT_EQ(ds.configure(cfg), Status::kOk);
    ScanCounters c;
    for (int k = 0; k < 5; ++k) {
      run_scan(ds, vlp16_scan(hall(), 900, -18.0f + 0.5f * static_cast<float>(k), 1.0f, 0.0f, k), c);
      EXPECT_GE(ds.voxel_count(), budget * 3u / 4u) << "scan " << k;
      EXPECT_LE(ds.voxel_count(), budget);
    }
  }
}

TEST(VoxelDownsampler, StaysWithinTheStatedBoundOfTheExactVoxelizationOnRandomClouds) {
  ScanFilterConfig cfg;
  cfg.leaf_size_m = 0.1f;
  cfg.point_budget = 300;
  static VoxelDownsampler ds;
  for (uint32_t seed = 10; seed <= 14; ++seed) {
    SCOPED_TRACE(seed);
    ASSERT_EQ(ds.configure(cfg), Status::kOk);
    const auto pts = random_cloud(seed, 20000, 30.0f);
    ScanCounters c;
    run_scan(ds, pts, c, 100 + seed);
    EXPECT_GT(ds.level(), 0);
    EXPECT_EQ(c.accepted, static_cast<uint32_t>(std::count_if(pts.begin(), pts.end(), [&](const LidarPoint& p) { return ref_keep(cfg, p); })));
    EXPECT_GE(ds.voxel_count(), 210u);  // volumetric clutter, the hardest case: 70 %
    check_against_exact(cfg, ds, pts);
    // The bound is the base leaf plus the leaf of each level re-binned to, so below 2^(1/8) / (2^(1/8) - 1)
    // + 1 = 12.1 final leaves whatever the path.
    EXPECT_LT(ds.max_point_offset_m(), 12.1f * ds.leaf_size_m());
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
  EXPECT_EQ(ca.coarsenings, cb.coarsenings);
  for (size_t i = 0; i < a.voxel_count(); ++i) {
    EXPECT_EQ(a.centroid(i).x, b.centroid(i).x);
    EXPECT_EQ(a.centroid(i).y, b.centroid(i).y);
    EXPECT_EQ(a.centroid(i).z, b.centroid(i).z);
  }
}

TEST(VoxelDownsampler, IsDeterministicAndConfigureForgetsThePreviousScans) {
  ScanFilterConfig cfg;
  static VoxelDownsampler a, b;
  std::vector<std::vector<LidarPoint>> scans;
  for (int k = 0; k < 4; ++k) scans.push_back(vlp16_scan(hall(), 900, -15.0f + static_cast<float>(k), 0.0f, 0.0f, k));
  auto digest = [&](VoxelDownsampler& ds) {
    std::vector<uint32_t> bits;
    ScanCounters c;
    for (const auto& s : scans) {
      run_scan(ds, s, c);
      for (const Vec3f& p : output(ds)) {
        uint32_t w[3];
        std::memcpy(w, &p, sizeof w);
        bits.insert(bits.end(), w, w + 3);
      }
      bits.push_back(ds.level());
    }
    bits.push_back(c.coarsenings);
    return bits;
  };
  ASSERT_EQ(a.configure(cfg), Status::kOk);
  ASSERT_EQ(b.configure(cfg), Status::kOk);
  a.carry_start_level(true);
  b.carry_start_level(true);
  const auto first = digest(a);
  EXPECT_EQ(first, digest(b));
  ASSERT_EQ(a.configure(cfg), Status::kOk);  // forgets the start level the scans above left
  EXPECT_EQ(first, digest(a));
}

TEST(VoxelDownsampler, WithTheCarryOverASparserSceneIsUnderfilledForAtMostOneScan) {
  // Dense hall scans leave a high start level; a much sparser (but still over-budget) scene then
  // starts too coarse once, and the next scan is back above three quarters.
  ScanFilterConfig cfg;
  static VoxelDownsampler ds;
  ASSERT_EQ(ds.configure(cfg), Status::kOk);
  ds.carry_start_level(true);
  ScanCounters c;
  for (int k = 0; k < 3; ++k) run_scan(ds, vlp16_scan(hall(), 1800, -15.0f, 0.0f, 0.0f, k), c);
  const uint8_t dense_level = ds.level();
  auto sparse = vlp16_scan(hall(), 1800, -15.0f, 0.0f, 0.0f, 9);
  sparse.resize(4000);  // a few degrees of azimuth: just over the budget at the base leaf
  ASSERT_GT(voxelize(cfg, sparse, 1.0f / cfg.leaf_size_m).size(), cfg.point_budget);
  run_scan(ds, sparse, c);
  EXPECT_LT(ds.voxel_count(), cfg.point_budget * 3u / 4u) << "the start level carried over is too coarse once";
  run_scan(ds, sparse, c);
  EXPECT_LT(ds.level() + 4, dense_level);
  EXPECT_GE(ds.voxel_count(), cfg.point_budget * 3u / 4u);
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
    EXPECT_LE(ds.level(), VoxelDownsampler::kMaxLevel);
    EXPECT_EQ(c.points_in, all_counted(c));
    if (budget >= 100) {
      EXPECT_EQ(c.dropped_budget, 0u) << "coarsening, not truncation, keeps the scan";
      // Uniform random volume, the hardest case for re-binning: a level merges 2^(3/8) voxels into one.
      EXPECT_GE(ds.voxel_count(), budget * 7u / 10u) << "coarsened no more than needed";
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
      {1e30f, -1e30f, 1e30f, 0, 0, 0},                                  // too far (r^2 overflows to inf)
      {5, 0, 3.5f, 0, 0, 0},                                            // height
      {-0.5f, 0.3f, -0.5f, 0, 0, 0},                                    // self hit (r = 0.77 m)
      {5, 5, 0, 0, 0, 0},                                               // kept
  };
  ScanCounters c;
  ds.add(pts, sizeof pts / sizeof pts[0], c);
  EXPECT_EQ(c.points_in, 9u);
  EXPECT_EQ(c.dropped_non_finite, 3u);
  EXPECT_EQ(c.dropped_too_near, 1u);
  EXPECT_EQ(c.dropped_too_far, 2u);
  EXPECT_EQ(c.dropped_height, 1u);
  EXPECT_EQ(c.dropped_self_hit, 1u);
  EXPECT_EQ(c.accepted, 1u);
  EXPECT_EQ(ds.voxel_count(), 1u);
}

TEST(VoxelDownsampler, AllPointsInOneVoxelStayOneVoxelAtTheBaseLeaf) {
  ScanFilterConfig cfg;
  cfg.point_budget = 1;
  static VoxelDownsampler ds;
  ASSERT_EQ(ds.configure(cfg), Status::kOk);
  std::vector<LidarPoint> pts(30000, LidarPoint{3.05f, -2.05f, 0.45f, 0, 0, 0});
  ScanCounters c;
  run_scan(ds, pts, c);
  EXPECT_EQ(ds.voxel_count(), 1u);
  EXPECT_EQ(ds.level(), 0);
  EXPECT_EQ(c.coarsenings, 0u);
  EXPECT_EQ(c.accepted, 30000u);
  EXPECT_NEAR(ds.centroid(0).x, 3.05f, 1e-3f);
}

TEST(VoxelDownsampler, BudgetOfOneCoarsensToTheLimitThenDropsAndCountsThem) {
  ScanFilterConfig cfg;
  cfg.point_budget = 1;
  static VoxelDownsampler ds;
  ASSERT_EQ(ds.configure(cfg), Status::kOk);
  const LidarPoint far_apart[] = {{50, 0, 0, 0, 0, 0}, {-50, 0, 0, 0, 0, 0}, {0, 50, 0, 0, 0, 0}, {1, 1, 1, 0, 0, 0}};
  ScanCounters c;
  for (int k = 0; k < 3; ++k) run_scan(ds, std::vector<LidarPoint>(far_apart, far_apart + 4), c);
  EXPECT_EQ(ds.voxel_count(), 1u);
  EXPECT_LE(ds.level(), VoxelDownsampler::kMaxLevel);
  EXPECT_EQ(c.points_in, 12u);
  EXPECT_EQ(c.points_in, all_counted(c));
  EXPECT_GT(c.accepted, 3u);  // the first point of each scan at least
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
  for (uint16_t budget : {1, 64, 1024}) {
    SCOPED_TRACE(budget);
    ScanFilterConfig cfg;
    cfg.point_budget = budget;
    static VoxelDownsampler ds;
    ASSERT_EQ(ds.configure(cfg), Status::kOk);
    std::mt19937 rng(99 + budget);
    std::vector<LidarPoint> pts(20000);
    for (auto& p : pts) {
      const uint32_t b[3] = {static_cast<uint32_t>(rng()), static_cast<uint32_t>(rng()), static_cast<uint32_t>(rng())};
      std::memcpy(&p.x, &b[0], 4);
      std::memcpy(&p.y, &b[1], 4);
      // Half the z values small so that some points pass the crops and reach the grid.
      if (b[2] & 1) {
        std::memcpy(&p.z, &b[2], 4);
      } else {
        p.z = static_cast<float>(b[2] % 5000) * 1e-3f - 2.5f;
        p.x = static_cast<float>(b[0] % 100000) * 1e-3f - 50.0f;
        p.y = static_cast<float>(b[1] % 100000) * 1e-3f - 50.0f;
      }
    }
    ScanCounters c;
    ds.add(pts.data(), pts.size(), c);
    EXPECT_EQ(c.points_in, all_counted(c));
    EXPECT_GT(c.dropped_non_finite, 0u);
    EXPECT_GT(c.accepted, 0u);
    EXPECT_LE(ds.voxel_count(), budget);
    for (size_t i = 0; i < ds.voxel_count(); ++i) EXPECT_TRUE(std::isfinite(ds.centroid(i).x));
  }
}

}  // namespace
}  // namespace muitare::firmware
