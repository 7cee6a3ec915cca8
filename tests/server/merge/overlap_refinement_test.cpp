// Refinement of a merged T over the accumulated overlap (server/merge/overlap_refinement.hpp): a drifted
// T is corrected, a pair that disagrees with T cannot drag it, a correction too large for a refinement
// or an unobservable overlap is refused, hostile input is refused without a crash; and in the engine the
// sub-maps follow an accepted refinement.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "server/merge/merge_engine.hpp"
#include "server/merge/overlap_refinement.hpp"
#include "server/merge/submap_graph.hpp"
#include "tests/server/merge/scenario.hpp"
#include "tests/server/merge/synthetic_world.hpp"

namespace muitare::server::merge {
namespace {

using test::planar;

// Keyframes of two agents in one world: a's frame is W, b's frame is A_b with T_W_Ab = truth.
struct Overlap {
  std::vector<Eigen::Isometry3d> T_Aa_Sa, T_Ab_Sb;
  std::vector<std::vector<Eigen::Vector3f>> pts_a, pts_b;
  Eigen::Isometry3d truth = planar(3.0, -2.0, 0.4);  // T_Aa_Ab

  std::vector<OverlapPairInput> pairs(const Eigen::Isometry3d& pair_T) const {
    std::vector<OverlapPairInput> out;
    for (size_t k = 0; k < T_Aa_Sa.size(); ++k) out.push_back({&T_Aa_Sa[k], &pts_a[k], &T_Ab_Sb[k], &pts_b[k], pair_T});
    return out;
  }
};

Overlap room_overlap(const test::World& world, int n, double x0, double dx, double y) {
  Overlap o;
  test::Lidar lidar;
  lidar.azimuth_steps = 360;
  std::mt19937 rng(5);
  for (int k = 0; k < n; ++k) {
    const Eigen::Isometry3d T_W_Sa = planar(x0 + dx * k, y, 0.1 * k, 0.5);
    const Eigen::Isometry3d T_W_Sb = planar(x0 + dx * k + 0.6, y + 0.4, -0.2 * k, 0.5);  // near, another view
    o.T_Aa_Sa.push_back(T_W_Sa);
    o.T_Ab_Sb.push_back(o.truth.inverse() * T_W_Sb);
    o.pts_a.push_back(test::scan(world, T_W_Sa, lidar, rng));
    o.pts_b.push_back(test::scan(world, T_W_Sb, lidar, rng));
  }
  return o;
}

test::World cluttered_room() {
  test::World room;
  room.add_room(0, 0, 24, 16);
  room.add_clutter(0.5, 0.5, 23.5, 15.5, 30, 3, {Eigen::Vector4d(2, 6, 22, 10)});
  return room;
}

std::vector<registration::IcpStage> stages() { return {{0.6, 3.0}, {0.3, 1.0}, {0.15, 0.5}}; }

double trans_err(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) { return cycle_error(a, b).translation_m; }
double rot_err_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return cycle_error(a, b).rotation_rad * 180.0 / std::numbers::pi;
}

TEST(OverlapRefinement, ADriftedTransformIsCorrected) {
  const Overlap o = room_overlap(cluttered_room(), 6, 4.0, 3.0, 8.0);
  const Eigen::Isometry3d drifted = o.truth * planar(0.35, -0.25, 0.03);  // 0.43 m, 1.7 deg off
  const auto r = refine_overlap(drifted, o.pairs(drifted), OverlapRefinementConfig{}, RefinementGates{}, stages(), registration::IcpConfig{});
  ASSERT_TRUE(r.accepted()) << to_string(r.verdict) << " inliers " << r.icp.inlier_ratio;
  EXPECT_EQ(r.pairs_agreeing, 6);
  EXPECT_EQ(r.keyframes_used, 6);
  EXPECT_LT(trans_err(r.T_Aa_Ab, o.truth), 0.05);
  EXPECT_LT(rot_err_deg(r.T_Aa_Ab, o.truth), 0.3);
  EXPECT_NEAR(r.change_m, trans_err(drifted, r.T_Aa_Ab), 1e-9);
}

TEST(OverlapRefinement, APairThatDisagreesWithTCannotDragIt) {
  const test::World room = cluttered_room();
  const Overlap o = room_overlap(room, 6, 4.0, 3.0, 8.0);
  const Eigen::Isometry3d good = o.truth * planar(0.05, 0.02, 0.005);
  auto pairs = o.pairs(good);
  // A false match: b's keyframe is of another place (12 m away in W), its pair implies a T 12 m off.
  test::Lidar lidar;
  lidar.azimuth_steps = 360;
  std::mt19937 rng(9);
  const Eigen::Isometry3d T_Ab_Sb_bad = o.truth.inverse() * planar(4.0, 2.0, 1.0, 0.5);
  const auto pts_bad = test::scan(room, planar(4.0, 2.0, 1.0, 0.5), lidar, rng);
  const Eigen::Isometry3d T_Aa_Sa_bad = planar(16.0, 2.0, 1.0, 0.5);
  const auto pts_a_bad = test::scan(room, T_Aa_Sa_bad, lidar, rng);
  for (int k = 0; k < 3; ++k) pairs.push_back({&T_Aa_Sa_bad, &pts_a_bad, &T_Ab_Sb_bad, &pts_bad, good * planar(12.0, 0, 0.5)});
  const auto with_bad = refine_overlap(good, pairs, OverlapRefinementConfig{}, RefinementGates{}, stages(), registration::IcpConfig{});
  const auto without = refine_overlap(good, o.pairs(good), OverlapRefinementConfig{}, RefinementGates{}, stages(), registration::IcpConfig{});
  ASSERT_TRUE(with_bad.accepted()) << to_string(with_bad.verdict);
  ASSERT_TRUE(without.accepted());
  EXPECT_EQ(with_bad.pairs_agreeing, 6);  // the three false pairs are left out
  EXPECT_LT(trans_err(with_bad.T_Aa_Ab, without.T_Aa_Ab), 1e-6);
  EXPECT_LT(trans_err(with_bad.T_Aa_Ab, o.truth), 0.05);
  // Let in (no agreement test), the false pairs' clouds do enter the alignment: the test is what keeps them out.
  OverlapRefinementConfig lax;
  lax.pair_agreement_m = 1e9;
  lax.pair_agreement_rad = 1e9;
  const auto let_in = refine_overlap(good, pairs, lax, RefinementGates{}, stages(), registration::IcpConfig{});
  EXPECT_EQ(let_in.pairs_agreeing, 9);
  EXPECT_GT(let_in.keyframes_used, 6);
}

TEST(OverlapRefinement, ACorrectionTooLargeForARefinementIsRefused) {
  const Overlap o = room_overlap(cluttered_room(), 6, 4.0, 3.0, 8.0);
  const Eigen::Isometry3d off = o.truth * planar(0.6, 0.4, 0.06);  // 0.72 m, 3.4 deg
  OverlapRefinementConfig cfg;
  cfg.max_translation_m = 0.3;
  const auto r = refine_overlap(off, o.pairs(off), cfg, RefinementGates{}, stages(), registration::IcpConfig{});
  EXPECT_FALSE(r.accepted());
  EXPECT_TRUE(r.verdict == RefinementVerdict::kTooLargeChange || r.verdict == RefinementVerdict::kIcpFailed) << to_string(r.verdict);
  EXPECT_LT(trans_err(r.T_Aa_Ab, off), 1e-12);  // the current T is kept
}

TEST(OverlapRefinement, AnUnobservableOverlapIsRefused) {
  test::World corridor;
  corridor.add(-200, -2.2, 200, -2.0, 3.0);
  corridor.add(-200, 2.0, 200, 2.2, 3.0);
  const Overlap o = room_overlap(corridor, 4, 0.0, 2.0, 0.0);
  const Eigen::Isometry3d T = o.truth * planar(0.1, 0.0, 0.0);
  const auto r = refine_overlap(T, o.pairs(T), OverlapRefinementConfig{}, RefinementGates{}, stages(), registration::IcpConfig{});
  EXPECT_FALSE(r.accepted());
  EXPECT_TRUE(r.verdict == RefinementVerdict::kUnobservable || r.verdict == RefinementVerdict::kIcpFailed) << to_string(r.verdict);
  EXPECT_LT(trans_err(r.T_Aa_Ab, T), 1e-12);
}

TEST(OverlapRefinement, HostileInputIsRefusedWithoutACrash) {
  const Eigen::Isometry3d T = planar(1, 2, 0.3);
  EXPECT_EQ(refine_overlap(T, {}, OverlapRefinementConfig{}, RefinementGates{}, stages(), registration::IcpConfig{}).verdict, RefinementVerdict::kTooFewPairs);
  std::vector<OverlapPairInput> nulls(5);  // null pointers
  EXPECT_EQ(refine_overlap(T, nulls, OverlapRefinementConfig{}, RefinementGates{}, stages(), registration::IcpConfig{}).verdict, RefinementVerdict::kTooFewPairs);
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  const std::vector<Eigen::Vector3f> empty;
  std::vector<Eigen::Vector3f> nan_pts(100, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  std::vector<OverlapPairInput> junk = {{&I, &empty, &I, &empty, T}, {&I, &nan_pts, &I, &nan_pts, T}, {&I, &nan_pts, &I, &empty, T}};
  const auto r = refine_overlap(T, junk, OverlapRefinementConfig{}, RefinementGates{}, stages(), registration::IcpConfig{});
  EXPECT_FALSE(r.accepted());
  EXPECT_LT(trans_err(r.T_Aa_Ab, T), 1e-12);
  OverlapRefinementConfig zero;
  zero.max_keyframes = 0;  // clamped to 2, not a division by zero
  const Overlap o = room_overlap(cluttered_room(), 3, 4.0, 3.0, 8.0);
  EXPECT_LE(refine_overlap(o.truth, o.pairs(o.truth), zero, RefinementGates{}, stages(), registration::IcpConfig{}).keyframes_used, 2);
}

TEST(SubmapGraph, AnUpdatedEdgeMovesTheMembersThatHangOnIt) {
  SubmapGraph g;
  const SegmentId s1{1, 1}, s2{2, 1}, s3{3, 1};
  g.add_edge({s1, s2, planar(10, 0, 0)});
  g.add_edge({s2, s3, planar(0, 5, 0)});
  EXPECT_TRUE(g.update_edge(s2, s1, planar(-11, 0, 0)));  // given the other way round: b into a is its inverse
  const auto T13 = g.relative(s1, s3);
  ASSERT_TRUE(T13.has_value());
  EXPECT_LT(trans_err(*T13, planar(11, 5, 0)), 1e-9);
  EXPECT_FALSE(g.update_edge(s1, s3, planar(0, 0, 0)));  // no such edge
}

// In the engine: the true overlap of the closed-loop scenario keeps growing after the merge; the merged
// connection is re-aligned over it, stays right, and the sub-map's T_M_A is the refined one.
TEST(OverlapRefinement, TheEngineRefinesAMergedConnectionAndTheSubmapFollows) {
  MergeConfig cfg;
  const auto r = test::run(test::overlap_scenario(), cfg);
  ASSERT_EQ(r.stats.merges, 1u);
  EXPECT_GE(r.stats.refinement_attempts, 1u);
  EXPECT_GE(r.stats.refinements, 1u);
  const CandidateView* merged = nullptr;
  for (const auto& c : r.candidates) {
    if (c.state == CandidateState::kMerged) merged = &c;
  }
  ASSERT_NE(merged, nullptr);
  EXPECT_GT(merged->colocated_pairs, merged->overlap_length);
  const Eigen::Isometry3d truth = r.T_W_A.at(merged->a.agent).inverse() * r.T_W_A.at(merged->b.agent);
  EXPECT_LT(trans_err(merged->T_Aa_Ab, truth), 0.05);
  EXPECT_LT(rot_err_deg(merged->T_Aa_Ab, truth), 0.3);
  int refined_events = 0;
  for (const auto& e : r.events) refined_events += e.kind == MergeEvent::Kind::kRefined ? 1 : 0;
  EXPECT_EQ(refined_events, merged->refinements);
  ASSERT_EQ(r.submaps.size(), 1u);
  const auto& m = r.submaps[0];
  Eigen::Isometry3d T_M_a = Eigen::Isometry3d::Identity(), T_M_b = Eigen::Isometry3d::Identity();
  for (const auto& mem : m.members) {
    if (mem.segment == merged->a) T_M_a = mem.T_M_A;
    if (mem.segment == merged->b) T_M_b = mem.T_M_A;
  }
  EXPECT_LT(trans_err(T_M_a.inverse() * T_M_b, merged->T_Aa_Ab), 1e-9);

  cfg.refinement.enabled = false;
  const auto off = test::run(test::overlap_scenario(), cfg);
  EXPECT_EQ(off.stats.refinement_attempts, 0u);
  for (const auto& c : off.candidates) {
    if (c.state == CandidateState::kMerged) {
      EXPECT_LT(trans_err(c.T_Aa_Ab, c.T_Aa_Ab_at_merge), 1e-12);
    }
  }
}

}  // namespace
}  // namespace muitare::server::merge
