// The voxel traversal marks exactly the voxels a brute-force segment-box test finds.
#include "sim/metrics/explored_volume.hpp"

#include <gtest/gtest.h>

#include <random>

namespace muitare::sim {
namespace {

bool segment_hits_box(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double len, const Eigen::Vector3d& lo,
                      const Eigen::Vector3d& hi) {
  double t0 = 0, t1 = len;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (o[k] < lo[k] || o[k] > hi[k]) return false;
      continue;
    }
    double a = (lo[k] - o[k]) / d[k], b = (hi[k] - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t0 <= t1;
}

TEST(ExploredVolume, TraversalEqualsBruteForce) {
  Aabb b;
  b.min = {0, 0, 0};
  b.max = {12, 10, 6};
  ExploredVolume ev(b, 1.0, 5.0);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  struct Ray {
    Eigen::Vector3d o, d;
    double range;
  };
  std::vector<Ray> rays;
  int64_t previous = 0;
  for (int i = 0; i < 300; ++i) {
    Ray r{{u(rng) * 12, u(rng) * 10, u(rng) * 6},
          Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5).normalized(), u(rng) * 8};
    rays.push_back(r);
    ev.observe_ray(r.o, r.d, r.range, r.range < 7);
    EXPECT_GE(ev.explored_voxels(), previous);  // monotone
    previous = ev.explored_voxels();
  }
  int64_t brute = 0;
  const Eigen::Vector3i dims = ev.dims();
  for (int z = 0; z < dims.z(); ++z)
    for (int y = 0; y < dims.y(); ++y)
      for (int x = 0; x < dims.x(); ++x) {
        const Eigen::Vector3d lo(x, y, z), hi(x + 1, y + 1, z + 1);
        bool seen = false;
        for (const auto& r : rays)
          if (segment_hits_box(r.o, r.d, std::min(r.range, 5.0), lo, hi)) {
            seen = true;
            break;
          }
        brute += seen;
        EXPECT_EQ(ev.explored(x, y, z), seen) << x << " " << y << " " << z;
      }
  EXPECT_EQ(ev.explored_voxels(), brute);
  EXPECT_GT(brute, 100);
}

TEST(ExploredVolume, RaysOutsideTheGridMarkNothing) {
  Aabb b;
  b.min = {0, 0, 0};
  b.max = {4, 4, 4};
  ExploredVolume ev(b, 0.5, 10.0);
  ev.observe_ray({-5, 2, 2}, {0, 1, 0}, 10, true);      // parallel, outside
  ev.observe_ray({10, 10, 10}, {1, 0, 0}, 10, true);    // pointing away
  EXPECT_EQ(ev.explored_voxels(), 0);
  ev.observe_ray({-1, 2, 2}, {1, 0, 0}, 100, false);    // crosses: clipped to coverage range 10 -> 8 voxels
  EXPECT_EQ(ev.explored_voxels(), 8);
}

TEST(ExploredVolume, ExplorableCountsOnceAndIntersects) {
  Aabb b;
  b.min = {0, 0, 0};
  b.max = {4, 4, 4};
  ExploredVolume ev(b, 1.0, 10.0);
  ev.set_explorable({0.5, 0.5, 0.5});
  ev.set_explorable({0.6, 0.5, 0.5});
  ev.set_explorable({1.5, 0.5, 0.5});
  ev.set_explorable({-1, 0, 0});  // outside: ignored
  EXPECT_EQ(ev.explorable_voxels(), 2);
  ev.observe_ray({0.5, 0.5, 0.5}, {0, 1, 0}, 2.0, true);
  EXPECT_EQ(ev.explored_explorable_voxels(), 1);
  EXPECT_DOUBLE_EQ(ev.explorable_m3(), 2.0);
}

}  // namespace
}  // namespace muitare::sim
