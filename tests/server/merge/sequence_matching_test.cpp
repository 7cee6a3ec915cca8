#include "server/merge/sequence_matching.hpp"

#include <gtest/gtest.h>

#include "server/merge/submap_graph.hpp"
#include "tests/server/merge/synthetic_world.hpp"

namespace muitare::server::merge {
namespace {

KeyframeMatch m(size_t q, size_t t, double d = 0.1) { return KeyframeMatch{q, t, d, 0.0}; }

TEST(SequenceTracker, ChainsConsecutiveMatchesInConsistentOrder) {
  SequenceTracker tr(1);
  EXPECT_EQ(tr.add(m(10, 50)).length(), 1);
  EXPECT_EQ(tr.add(m(11, 49)).length(), 2);  // reverse direction is fine ...
  EXPECT_EQ(tr.add(m(12, 48)).direction, -1);
  EXPECT_EQ(tr.add(m(14, 47)).length(), 4);   // one skipped query keyframe (gap 1)
  EXPECT_EQ(tr.add(m(15, 49)).length(), 1);   // ... but not turning back: a new sequence
  const auto& s = tr.add(m(16, 46));
  EXPECT_EQ(s.length(), 5);
  EXPECT_NEAR(s.descriptor_sq_sum(), 5 * 0.01, 1e-12);
  EXPECT_EQ(tr.add(m(30, 46)).length(), 1);  // too far in query order
  EXPECT_EQ(tr.add(m(31, 90)).length(), 1);  // jump on the target side
}

TEST(SequenceTracker, OpenSequencesAndErase) {
  SequenceTracker tr(0);
  tr.add(m(1, 1));
  tr.add(m(2, 2));
  EXPECT_EQ(tr.open_at(3).size(), 1u);
  EXPECT_EQ(tr.open_at(4).size(), 0u);
  tr.erase_ending_with(m(2, 2));
  EXPECT_EQ(tr.open_at(3).size(), 0u);
}

TEST(IsMatchValid, AcceptsAgreeingPairsAndRejectsImplausibleOnes) {
  // Query agent frame turned by 90 degrees and offset: every pair implies the same transform.
  const Eigen::Isometry3d T_At_Aq = test::planar(5, -3, 1.5708);
  std::vector<Eigen::Isometry3d> pair_T;
  for (int i = 0; i < 5; ++i) {
    const Eigen::Isometry3d T_Aq_Sq = test::planar(2.0 * i, 0, 0.1 * i, 0.5);
    const Eigen::Isometry3d T_At_St = T_At_Aq * T_Aq_Sq;  // same place, same heading
    pair_T.push_back(pair_transform(T_Aq_Sq, T_At_St, 0.0));
    EXPECT_LT(cycle_error(T_At_Aq, pair_T.back()).translation_m, 1e-9);
  }
  EXPECT_TRUE(is_match_valid(pair_T, 8, 8, 2.0, 0.2));
  EXPECT_FALSE(is_match_valid(pair_T, 8, 1, 2.0, 0.2));  // one side barely moved
  auto bad = pair_T;
  bad[0] = test::planar(20, 0, 0);
  bad[4] = test::planar(-20, 0, 2);
  EXPECT_FALSE(is_match_valid(bad, 8, 8, 2.0, 0.2));
  EXPECT_FALSE(is_match_valid({}, 0, 0, 2.0, 0.2));
  bad = pair_T;
  bad[2].translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(is_match_valid(bad, 8, 8, 2.0, 0.2));
}

TEST(PairTransform, UsesTheDescriptorYaw) {
  // Two sensors at the same place, the query turned by +0.5 rad relative to the target sensor.
  const Eigen::Isometry3d T_W_At = test::planar(0, 0, 0), T_W_Aq = test::planar(3, 4, 1.0);
  const Eigen::Isometry3d T_W_St = test::planar(10, 10, 0.2, 0.5), T_W_Sq = test::planar(10, 10, 0.7, 0.5);
  const auto T = pair_transform(T_W_Aq.inverse() * T_W_Sq, T_W_At.inverse() * T_W_St, 0.5);
  EXPECT_LT(cycle_error(T_W_At.inverse() * T_W_Aq, T).translation_m, 1e-9);
  EXPECT_LT(cycle_error(T_W_At.inverse() * T_W_Aq, T).rotation_rad, 1e-9);
}

}  // namespace
}  // namespace muitare::server::merge
