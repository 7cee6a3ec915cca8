// Refinement of a merged connection's T_Aa_Ab as its overlap keeps growing after the merge (issue #5's
// precision). The merge aligns the overlap seen so far (at most merge_icp_max_keyframes pairs); the agents
// go on meeting places the other has seen, and each new matched pair is more of the same overlap. This
// core aligns the accumulated overlap as one problem: the clouds of up to max_keyframes pairs, spread
// evenly over every pair whose own transform agrees with the current T, one ICP from the current T.
// The result is accepted only as a correction of T, never as a new decision: converged, enough inliers,
// horizontally observable, and within max_translation_m / max_rotation_rad of the current T. A pair that
// disagrees with T (a false match the extension let in) is left out, so it cannot drag a good T.
// Pure: values in, a result struct out; no engine state, no I/O.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "server/registration/icp.hpp"

namespace muitare::server::merge {

struct OverlapRefinementConfig {
  bool enabled = true;
  // When: once the overlap has grown by at least min_new_pairs pairs since the merge or the last
  // refinement, and to at least growth_ratio times the pairs aligned then (re-runs become rarer as the
  // overlap grows: each accepted refinement moves the sub-map frame, and the server rebuilds a moved
  // sub-map's planner from its keyframes).
  int min_new_pairs = 4;
  double growth_ratio = 1.5;
  // The overlap is more than the pairs Scan Context recognised: after the merge, every keyframe that T
  // puts within this of a keyframe of the other side (3-D, the reports' overlap radius) is paired with it.
  double colocated_radius_m = 2.0;
  // 48: on 72 HIL replays 24 gave the same translation (median 0.10 m at the overlap) but rotation within
  // 1 degree for 63 of 89 merged connections against 66 (session 8).
  int max_keyframes = 48;  // keyframes of each side in the clouds, spread evenly over the agreeing pairs
  // A pair takes part only when the transform it implies (its two sensors coincide up to its yaw) is
  // within these of the current T (the sequence tolerances of IsMatchValid).
  double pair_agreement_m = 2.0;
  double pair_agreement_rad = 0.20;
  // A correction larger than this is not a refinement (the merge's overlap was already aligned): refused.
  double max_translation_m = 1.0;
  double max_rotation_rad = 0.05;  // about 3 degrees
};

// The quality gates a refinement must pass, the merge's own (the engine passes MergeConfig's
// icp_min_inlier_ratio, min_horizontal_observability and icp_max_point_range_m): an argument of their own
// so that no field of OverlapRefinementConfig is silently replaced (before session 9 these three lived in
// that config and the engine overwrote them).
struct RefinementGates {
  double min_inlier_ratio = 0.5;
  double min_horizontal_observability = 0.3;
  double max_point_range_m = 25.0;  // points farther from their own sensor are left out (as at the merge)
};

// One matched keyframe pair of the overlap: a's keyframe (target side) and b's (source side).
struct OverlapPairInput {
  const Eigen::Isometry3d* T_Aa_Sa = nullptr;
  const std::vector<Eigen::Vector3f>* points_Sa = nullptr;
  const Eigen::Isometry3d* T_Ab_Sb = nullptr;
  const std::vector<Eigen::Vector3f>* points_Sb = nullptr;
  Eigen::Isometry3d pair_T_Aa_Ab = Eigen::Isometry3d::Identity();  // the transform this pair alone implies
};

enum class RefinementVerdict : uint8_t {
  kAccepted,
  kTooFewPairs,     // fewer than 2 pairs agree with the current T
  kIcpFailed,       // not converged or too few inliers
  kUnobservable,    // the accumulated overlap leaves a horizontal direction free
  kTooLargeChange,  // farther from the current T than a refinement may move it
};
const char* to_string(RefinementVerdict v);

struct RefinementResult {
  RefinementVerdict verdict = RefinementVerdict::kTooFewPairs;
  Eigen::Isometry3d T_Aa_Ab = Eigen::Isometry3d::Identity();  // the refined T (the current one unless accepted)
  registration::IcpResult icp;
  int pairs_agreeing = 0;  // pairs whose own transform agrees with the current T
  int keyframes_used = 0;  // keyframes of each side whose points entered the clouds (at most max_keyframes)
  double change_m = 0, change_rad = 0;  // refined against current
  bool accepted() const { return verdict == RefinementVerdict::kAccepted; }
};

// stages / icp: the ICP schedule and settings (the engine passes those of its merge ICP).
RefinementResult refine_overlap(const Eigen::Isometry3d& current_T_Aa_Ab, const std::vector<OverlapPairInput>& pairs,
                                const OverlapRefinementConfig& config, const RefinementGates& gates,
                                const std::vector<registration::IcpStage>& stages,
                                const registration::IcpConfig& icp);

}  // namespace muitare::server::merge
