#include "server/merge/scan_context.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "server/merge/ring_key_index.hpp"
#include "tests/server/merge/synthetic_world.hpp"

namespace muitare::server::merge {
namespace {

test::World clutter_world(uint32_t seed) {
  test::World w;
  w.add_room(-20, -20, 20, 20);
  w.add_clutter(-19, -19, 19, 19, 40, seed, 0.0);
  return w;
}

TEST(ScanContext, RecoversYawByColumnShift) {
  const auto world = clutter_world(3);
  std::mt19937 rng(1);
  test::Lidar lidar;
  const auto a = scan(world, test::planar(0, 0, 0, 0.5), lidar, rng);
  const double yaw = 0.6;  // the second sensor is turned by +0.6 rad
  const auto b = scan(world, test::planar(0.3, 0, yaw, 0.5), lidar, rng);
  ScanContextConfig cfg;
  const auto sa = make_scan_context(a, cfg), sb = make_scan_context(b, cfg);
  // Query b against candidate a: yaw of T_a_b = +0.6 rad, within one 6-degree sector.
  const auto m = compare(sb, sa);
  EXPECT_LT(m.distance, 0.25);
  EXPECT_NEAR(m.yaw_rad, yaw, 2 * std::numbers::pi / cfg.sectors);
  // A place 15 m away looks different.
  const auto c = scan(world, test::planar(12, 9, 0, 0.5), lidar, rng);
  EXPECT_GT(compare(make_scan_context(c, cfg), sa).distance, m.distance + 0.1);
}

TEST(ScanContext, HostileInput) {
  ScanContextConfig cfg;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const auto sc = make_scan_context({{nan, 0, 0}, {1e30f, 0, 0}, {0, 0, 0}}, cfg);
  ASSERT_FALSE(sc.empty());
  for (float v : sc.cells) EXPECT_EQ(v, 0.0f);
  EXPECT_EQ(compare(sc, sc).distance, 1.0);  // nothing to compare: maximal distance
  ScanContextConfig bad;
  bad.rings = 0;
  EXPECT_TRUE(make_scan_context({{1, 1, 1}}, bad).empty());
  EXPECT_EQ(compare(ScanContext{}, sc).distance, 1.0);
}

TEST(RingKeyIndex, FindsTheNearestKeysAsItGrows) {
  RingKeyIndex index(4);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<std::vector<float>> keys;
  for (int i = 0; i < 500; ++i) {
    keys.push_back({u(rng), u(rng), u(rng), u(rng)});
    ASSERT_TRUE(index.add(keys.back()));
  }
  EXPECT_FALSE(index.add({1, 2}));  // wrong dimension
  for (int q = 0; q < 20; ++q) {
    const auto& key = keys[static_cast<size_t>(q * 17)];
    const auto nn = index.nearest(key, 3);
    ASSERT_EQ(nn.size(), 3u);
    EXPECT_EQ(nn[0].first, static_cast<size_t>(q * 17));
    EXPECT_FLOAT_EQ(nn[0].second, 0.0f);
    EXPECT_LE(nn[1].second, nn[2].second);
  }
  EXPECT_TRUE(index.nearest({1, 2}, 3).empty());
}

}  // namespace
}  // namespace muitare::server::merge
