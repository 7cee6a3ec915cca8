#include "server/merge/merge_engine.hpp"

#include <gtest/gtest.h>

#include <cstdio>

#include "tests/server/merge/scenario.hpp"

namespace muitare::server::merge {
namespace {

void print(const test::RunResult& r, const char* label) {
  for (const auto& e : r.events) {
    std::printf("[%s] t=%6.1f %-22s cand=%llu a=%u/%u b=%u/%u w=%.3f agent=%u reason=%s\n", label, e.time_s,
                to_string(e.kind), static_cast<unsigned long long>(e.candidate), e.a.agent, e.a.session, e.b.agent,
                e.b.session, e.w, e.agent, to_string(e.reason));
  }
  for (const auto& c : r.candidates) {
    std::printf("[%s] candidate %llu state=%s L=%d w=%.3f gain=%.4f verify=%.1f m %.1f s\n", label,
                static_cast<unsigned long long>(c.id), to_string(c.state), c.overlap_length, c.w, c.gain,
                c.verify_distance_m, c.verify_time_s);
  }
  std::printf("[%s] place matches %llu, invalid sequences %llu, merges %llu, rejections %llu, worst error %.3f m %.3f deg\n",
              label, static_cast<unsigned long long>(r.stats.place_matches),
              static_cast<unsigned long long>(r.stats.sequences_invalid), static_cast<unsigned long long>(r.stats.merges),
              static_cast<unsigned long long>(r.stats.rejections), r.worst_merge_translation_error_m,
              r.worst_merge_rotation_error_deg);
}

bool merged(const test::RunResult& r) {
  return std::any_of(r.events.begin(), r.events.end(), [](const MergeEvent& e) { return e.kind == MergeEvent::Kind::kMerged; });
}

TEST(MergeEngineEndToEnd, MuiTareMergesATrueOverlapAccurately) {
  MergeConfig cfg;
  const auto r = test::run(test::overlap_scenario(), cfg);
  print(r, "mui-tare overlap");
  ASSERT_TRUE(merged(r));
  EXPECT_EQ(r.wrong_merges, 0);
  EXPECT_LT(r.worst_merge_translation_error_m, 0.2);
  EXPECT_LT(r.worst_merge_rotation_error_deg, 1.0);
  ASSERT_EQ(r.submaps.size(), 1u);
  EXPECT_EQ(r.submaps[0].members.size(), 2u);
}

// The degeneracy gate at the merge (MergeConfig::min_horizontal_observability) is wired: with a gate no
// alignment can pass, the true overlap is rejected `unobservable` instead of merged (with the default it
// merges, test above), and the rejection is a verdict (no re-detection merges it later).
TEST(MergeEngineEndToEnd, MuiTareRejectsAnUnobservableTransformAtTheMerge) {
  MergeConfig cfg;
  cfg.min_horizontal_observability = 1.01;
  const auto r = test::run(test::overlap_scenario(), cfg);
  print(r, "mui-tare overlap, impossible observability gate");
  EXPECT_FALSE(merged(r));
  EXPECT_TRUE(std::any_of(r.events.begin(), r.events.end(), [](const MergeEvent& e) {
    return e.kind == MergeEvent::Kind::kRejected && e.reason == RejectReason::kUnobservable;
  }));
  EXPECT_STREQ(to_string(RejectReason::kUnobservable), "unobservable");
  // The baselines do not apply it.
  cfg.strategy = MergeStrategy::kSmmr;
  EXPECT_TRUE(merged(test::run(test::overlap_scenario(), cfg)));
}

TEST(MergeEngineEndToEnd, MuiTareRejectsThePlantedFalseOverlap) {
  MergeConfig cfg;
  const auto r = test::run(test::aliased_scenario(), cfg);
  print(r, "mui-tare aliased");
  EXPECT_FALSE(merged(r));
  EXPECT_GE(r.stats.candidates, 1u) << "the aliased rooms must be detected as a candidate";
  // Agent 2 drives on past the aliased room: where T predicts agent 1's keyframes, its own do not match
  // (negative evidence), so the connection is removed, at the latest by the eq. 3 gain during verification.
  const bool rejected = std::any_of(r.events.begin(), r.events.end(), [](const MergeEvent& e) {
    return e.kind == MergeEvent::Kind::kRejected &&
           (e.reason == RejectReason::kLowGain || e.reason == RejectReason::kContradicted);
  });
  EXPECT_TRUE(rejected);
  EXPECT_EQ(r.submaps.size(), 2u);
}

TEST(MergeEngineEndToEnd, WithoutNegativeEvidenceTheGainRejectsTheFalseOverlapDuringVerification) {
  MergeConfig cfg;
  cfg.min_contradictions = 1 << 20;  // contradictions off: eq. 3 alone has to do it
  const auto r = test::run(test::aliased_scenario(), cfg);
  print(r, "mui-tare aliased, no contradictions");
  EXPECT_FALSE(merged(r));
  EXPECT_TRUE(r.any_request) << "a candidate below the threshold is verified actively";
  const bool rejected_low_gain = std::any_of(r.events.begin(), r.events.end(), [](const MergeEvent& e) {
    return e.kind == MergeEvent::Kind::kRejected && e.reason == RejectReason::kLowGain;
  });
  EXPECT_TRUE(rejected_low_gain);
}

TEST(MergeEngineEndToEnd, SmmrMergesTheFalseOverlap) {
  MergeConfig cfg;
  cfg.strategy = MergeStrategy::kSmmr;
  const auto r = test::run(test::aliased_scenario(), cfg);
  print(r, "smmr aliased");
  EXPECT_GE(r.wrong_merges, 1);
}

TEST(MergeEngineEndToEnd, TrustRepeatsThenDecides) {
  MergeConfig cfg;
  cfg.strategy = MergeStrategy::kTrust;
  const auto aliased = test::run(test::aliased_scenario(), cfg);
  print(aliased, "trust aliased");
  EXPECT_FALSE(merged(aliased));
  const auto overlap = test::run(test::overlap_scenario(), cfg);
  print(overlap, "trust overlap");
  EXPECT_TRUE(merged(overlap));
  EXPECT_EQ(overlap.wrong_merges, 0);
}

}  // namespace
}  // namespace muitare::server::merge

namespace muitare::server::merge {
namespace {

// A long corridor with a pillar every 8 m on both sides: every place looks like the places 8 m away.
test::Scenario periodic_corridor() {
  test::Scenario sc;
  sc.world.add_room(0, 0, 160, 8);
  for (double x = 8; x < 160; x += 8) {
    sc.world.add(x - 0.3, 0.2, x + 0.3, 0.8, 3.0);
    sc.world.add(x - 0.3, 7.2, x + 0.3, 7.8, 3.0);
  }
  test::ScriptedAgent a1;
  a1.id = 1;
  a1.T_W_A = test::planar(40, 4, 0.0);
  a1.route_W = {{120, 4}};
  test::ScriptedAgent a2;
  a2.id = 2;
  a2.T_W_A = test::planar(52, 4, 0.0);
  a2.route_W = {{124, 4}};
  sc.agents = {a1, a2};
  sc.duration_s = 150;
  return sc;
}

TEST(MergeEngineEndToEnd, MuiTareDoesNotMergeOnMatchesThatAreNotUnique) {
  MergeConfig cfg;
  const auto r = test::run(periodic_corridor(), cfg);
  print(r, "mui-tare periodic corridor");
  // Every pair matches as well 8 or 16 m further on: w passes the threshold (L grows along the corridor),
  // but no pair is unique, so the candidate is verified until eq. 3 removes it.
  EXPECT_FALSE(merged(r));
  EXPECT_EQ(r.wrong_merges, 0);
  ASSERT_FALSE(r.candidates.empty());
  EXPECT_GE(r.candidates[0].w, cfg.merge_threshold);
  EXPECT_EQ(r.candidates[0].state, CandidateState::kRejected);
  MergeConfig smmr;
  smmr.strategy = MergeStrategy::kSmmr;
  const auto s = test::run(periodic_corridor(), smmr);
  print(s, "smmr periodic corridor");
  EXPECT_GE(s.wrong_merges, 1) << "the corridor must fool the aggressive baseline, else it tests nothing";
}

}  // namespace
}  // namespace muitare::server::merge
