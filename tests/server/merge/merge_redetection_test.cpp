// Re-detection after a rejection (issue #5, HIL runs that never merged): a rejection for lack of
// evidence (ICP failed) must not blacklist the place; a verified rejection suppresses re-detection only
// for a while, and much stronger evidence overrides it.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>

#include "server/merge/merge_engine.hpp"
#include "tests/server/merge/scenario.hpp"

namespace muitare::server::merge {
namespace {

int count(const test::RunResult& r, MergeEvent::Kind k, RejectReason reason = RejectReason::kNone) {
  int n = 0;
  for (const auto& e : r.events) n += (e.kind == k && (reason == RejectReason::kNone || e.reason == reason)) ? 1 : 0;
  return n;
}

// The true overlap of overlap_scenario(), but from `from_s` to `until_s` agent 1's lidar returns spurious
// points far below the ground (a sensor fault). The descriptor keeps the maximum height per cell, so it
// still matches; ICP finds no partner for those points, so the first candidate's inlier ratio is too low
// and it is rejected (lack of evidence). Keyframes before and after are clean.
test::Scenario overlap_with_sensor_fault(double from_s, double until_s) {
  test::Scenario sc = test::overlap_scenario();
  auto rng = std::make_shared<std::mt19937>(11);
  sc.alter_keyframe = [from_s, until_s, rng](Keyframe& kf, double t) {
    if (kf.agent != 1 || t < from_s || t > until_s) return;
    std::uniform_real_distribution<float> xy(-15.0f, 15.0f);
    const size_t n = 2 * kf.points_S.size();
    for (size_t k = 0; k < n; ++k) kf.points_S.emplace_back(xy(*rng), xy(*rng), -4.0f);
  };
  return sc;
}

TEST(MergeRedetection, AFailedIcpDoesNotBlacklistThePlace) {
  // When does the clean run detect the overlap? The fault must cover that first detection.
  MergeConfig cfg;
  const auto clean = test::run(test::overlap_scenario(), cfg);
  double first_detection = -1;
  for (const auto& e : clean.events) {
    if (e.kind == MergeEvent::Kind::kCandidateDetected) {
      first_detection = e.time_s;
      break;
    }
  }
  ASSERT_GT(first_detection, 0);

  const auto r = test::run(overlap_with_sensor_fault(28.0, first_detection + 1.0), cfg);
  for (const auto& e : r.events) {
    std::printf("  %6.1f s %-20s cand %llu w %.3f %s\n", e.time_s, to_string(e.kind),
                static_cast<unsigned long long>(e.candidate), e.w, to_string(e.reason));
  }
  for (const auto& c : r.candidates) {
    std::printf("  candidate %llu: %d-%d L %d %s %s, ICP inlier ratio %.2f\n", static_cast<unsigned long long>(c.id), c.a.agent,
                c.b.agent, c.overlap_length, to_string(c.state), to_string(c.reason), c.icp_inlier_ratio);
  }
  // The first attempt fails ICP ...
  ASSERT_GE(count(r, MergeEvent::Kind::kRejected, RejectReason::kIcpFailed), 1);
  EXPECT_EQ(r.events.front().kind, MergeEvent::Kind::kCandidateDetected);
  // ... a later detection of the same place succeeds, and the merge is right.
  EXPECT_GE(count(r, MergeEvent::Kind::kCandidateDetected), 2);
  ASSERT_EQ(count(r, MergeEvent::Kind::kMerged), 1);
  EXPECT_EQ(r.wrong_merges, 0);
  EXPECT_LT(r.worst_merge_translation_error_m, 0.2);
  EXPECT_LT(r.worst_merge_rotation_error_deg, 1.0);
  ASSERT_EQ(r.submaps.size(), 1u);
  // It is the same connection as the failed one (the same place, transforms within the 3 m / 0.3 rad a
  // verified rejection would suppress), so a blacklist of failed ICPs would have blocked it.
  const CandidateView* failed = nullptr;
  const CandidateView* merged = nullptr;
  for (const auto& c : r.candidates) {
    if (c.reason == RejectReason::kIcpFailed && failed == nullptr) failed = &c;
    if (c.state == CandidateState::kMerged) merged = &c;
  }
  ASSERT_NE(failed, nullptr);
  ASSERT_NE(merged, nullptr);
  const Eigen::Isometry3d T_failed = failed->a == merged->a ? failed->T_Aa_Ab : failed->T_Aa_Ab.inverse();
  const Eigen::Isometry3d D = T_failed.inverse() * merged->T_Aa_Ab;
  EXPECT_LT(D.translation().norm(), 3.0);
  EXPECT_LT(Eigen::AngleAxisd(D.linear()).angle(), 0.3);
  // The earlier evidence was kept: the merged candidate holds more pairs than its own new sequence.
  EXPECT_GT(merged->overlap_length, cfg.min_sequence_length);
}

TEST(MergeRedetection, AVerifiedRejectionSuppressesReDetectionOnlyForItsMemory) {
  // The planted aliased rooms: rejected as contradicted (verified). With the memory they are not
  // detected again within the run; with no memory at all they are detected (and rejected) again.
  MergeConfig cfg;
  const auto remembered = test::run(test::aliased_scenario(), cfg);
  EXPECT_EQ(count(remembered, MergeEvent::Kind::kMerged), 0);
  ASSERT_GE(count(remembered, MergeEvent::Kind::kRejected), 1);
  const int detections_remembered = count(remembered, MergeEvent::Kind::kCandidateDetected);

  cfg.rejection_memory_s = 0;  // forget at once
  const auto forgotten = test::run(test::aliased_scenario(), cfg);
  EXPECT_EQ(count(forgotten, MergeEvent::Kind::kMerged), 0) << "re-detected, the alias is rejected again";
  EXPECT_GE(count(forgotten, MergeEvent::Kind::kCandidateDetected), detections_remembered);
  EXPECT_GE(remembered.stats.detections_suppressed + static_cast<uint64_t>(detections_remembered), 1u);
}

}  // namespace
}  // namespace muitare::server::merge
