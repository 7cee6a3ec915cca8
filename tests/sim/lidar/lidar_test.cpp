// Lidar ranges against analytic geometry (plane, box, ramp) and the sweep's timing.
#include "sim/lidar/ray_caster.hpp"
#include "sim/lidar/spinning_lidar.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace muitare::sim {
namespace {

TEST(RayCaster, PlaneRangesMatchAnalytic) {
  TriangleMesh m;
  m.add_box_minmax({-200, -200, -1}, {200, 200, 0});
  const RayCaster rc(m);
  const SpinningLidar lidar(LidarConfig{});
  const Eigen::Vector3f o(3, -2, 0.72f);
  std::vector<float> d(16);
  for (int c = 0; c < lidar.columns(); c += 7) {
    rc.cast_distances(o, lidar.column_directions(c), 16, 0, 100, d.data());
    for (int r = 0; r < 16; ++r) {
      const double el = (-15.0 + 2.0 * r) * M_PI / 180.0;
      if (el < 0 && 0.72 / std::sin(-el) <= 100) {
        EXPECT_NEAR(d[r], 0.72 / std::sin(-el), 1e-4 * d[r] + 1e-5) << c << " " << r;
      } else {
        EXPECT_LT(d[r], 0.0f) << "ring " << r << " looks up or past max range";
      }
    }
  }
  // The single-ray path gives the same answer and an upward normal.
  const RayHit h = rc.cast(o, {0, 0, -1}, 0, 10);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.distance, 0.72, 1e-5);
  EXPECT_NEAR(h.normal.z(), 1.0, 1e-5);
}

TEST(RayCaster, BoxFacesAndNormals) {
  TriangleMesh m;
  m.add_box({10, 0, 1}, {1, 2, 1}, 0.0);
  const RayCaster rc(m);
  RayHit h = rc.cast({0, 0, 1}, {1, 0, 0}, 0, 100);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.distance, 9.0, 1e-5);
  EXPECT_NEAR(h.normal.x(), -1.0, 1e-5);  // outward face
  // Slanted ray to the +y face... from the side: hits x=9 plane at y = 0 + t*sin(a).
  const double a = 0.1;
  h = rc.cast({0, 0, 1}, Eigen::Vector3f(std::cos(a), std::sin(a), 0), 0, 100);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.distance, 9.0 / std::cos(a), 1e-4);
  // Misses above and beyond max range.
  EXPECT_FALSE(rc.cast({0, 0, 3}, {1, 0, 0}, 0, 100).hit);
  EXPECT_FALSE(rc.cast({0, 0, 1}, {1, 0, 0}, 0, 8.5f).hit);
  // Rotated box: a box yawed 90 degrees swaps its extents.
  TriangleMesh m2;
  m2.add_box({10, 0, 1}, {1, 2, 1}, M_PI / 2);
  const RayCaster rc2(m2);
  h = rc2.cast({0, 0, 1}, {1, 0, 0}, 0, 100);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.distance, 8.0, 1e-4);
}

TEST(RayCaster, RampSurfaceHeight) {
  TriangleMesh m;
  m.add_ramp(0, 18, -2, 2, -0.3, 0.0, 3.2, 0);  // rises along +x from 0 to 3.2 m
  const RayCaster rc(m);
  for (double x = 0.5; x < 18; x += 1.5) {
    const RayHit h = rc.cast(Eigen::Vector3f(static_cast<float>(x), 0.3f, 10.0f), {0, 0, -1}, 0, 20);
    ASSERT_TRUE(h.hit);
    EXPECT_NEAR(10.0 - h.distance, 3.2 * x / 18.0, 1e-4);
    EXPECT_NEAR(h.normal.z(), std::cos(std::atan(3.2 / 18.0)), 1e-4);
  }
  // A horizontal ray at 1 m height meets the slope where it rises to 1 m.
  const RayHit h = rc.cast({-5, 0, 1}, {1, 0, 0}, 0, 50);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.distance, 5.0 + 18.0 / 3.2, 1e-3);
}

TEST(SpinningLidar, ColumnsAndDirections) {
  LidarConfig cfg;
  const SpinningLidar l(cfg);
  EXPECT_EQ(l.columns(), 360);
  EXPECT_EQ(l.columns_swept_until(10000), 36u);   // 10 ms at 10 Hz
  EXPECT_EQ(l.columns_swept_until(100000), 360u);
  EXPECT_EQ(l.columns_swept_until(3600000000ULL), 3600u * 3600u);  // an hour, no drift
  EXPECT_EQ(l.azimuth_cdeg(90), 9000);
  EXPECT_NEAR(l.direction(0, 0).z(), std::sin(-15.0 * M_PI / 180), 1e-6);
  EXPECT_NEAR(l.direction(0, 15).z(), std::sin(15.0 * M_PI / 180), 1e-6);
  EXPECT_NEAR(l.direction(90, 7).y(), std::cos(-1.0 * M_PI / 180), 1e-6);
  for (int c = 0; c < l.columns(); c += 13)
    for (int r = 0; r < 16; ++r) EXPECT_NEAR(l.direction(c, r).norm(), 1.0, 1e-6);
}

}  // namespace
}  // namespace muitare::sim
