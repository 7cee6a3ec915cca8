#include "server/merge/submap_graph.hpp"

#include <gtest/gtest.h>

#include "tests/server/merge/synthetic_world.hpp"

namespace muitare::server::merge {
namespace {

TEST(SubmapGraph, UnionFindClustersAndChainsTransforms) {
  SubmapGraph g;
  const SegmentId s1{1, 0}, s2{2, 0}, s3{3, 0}, s4{4, 0}, s5{5, 0};
  for (auto s : {s5, s4, s3, s2, s1}) g.add_segment(s);
  EXPECT_EQ(g.submaps().size(), 5u);
  const Eigen::Isometry3d T12 = test::planar(1, 2, 0.3), T23 = test::planar(-4, 1, -1.0), T45 = test::planar(7, 0, 2.0);
  g.add_edge({s2, s3, T23});
  g.add_edge({s1, s2, T12});
  g.add_edge({s4, s5, T45});
  EXPECT_TRUE(g.same_submap(s1, s3));
  EXPECT_FALSE(g.same_submap(s1, s4));
  const auto maps = g.submaps();
  ASSERT_EQ(maps.size(), 2u);
  EXPECT_EQ(maps[0].anchor, s1);  // lowest segment anchors
  EXPECT_EQ(maps[1].anchor, s4);
  ASSERT_EQ(maps[0].T_M_A.size(), 3u);
  for (const auto& [seg, T] : maps[0].T_M_A) {
    if (seg == s3) {
      EXPECT_LT(cycle_error(T12 * T23, T).translation_m, 1e-9);
    }
    if (seg == s1) {
      EXPECT_LT(cycle_error(Eigen::Isometry3d::Identity(), T).translation_m, 1e-12);
    }
  }
  const auto rel = g.relative(s3, s1);
  ASSERT_TRUE(rel.has_value());
  EXPECT_LT(cycle_error((T12 * T23).inverse(), *rel).translation_m, 1e-9);
  EXPECT_FALSE(g.relative(s1, s5).has_value());
}

TEST(CycleError, MeasuresDisagreement) {
  const auto e = cycle_error(test::planar(1, 0, 0), test::planar(1, 0.5, 0.1));
  EXPECT_NEAR(e.translation_m, 0.5, 1e-9);
  EXPECT_NEAR(e.rotation_rad, 0.1, 1e-9);
}

}  // namespace
}  // namespace muitare::server::merge
