#include "server/merge/overlap_refinement.hpp"

#include <algorithm>
#include <set>

#include "server/merge/overlap_cloud.hpp"
#include "server/merge/submap_graph.hpp"
#include "server/merge/transform_checks.hpp"

namespace muitare::server::merge {

const char* to_string(RefinementVerdict v) {
  switch (v) {
    case RefinementVerdict::kAccepted: return "accepted";
    case RefinementVerdict::kTooFewPairs: return "too-few-pairs";
    case RefinementVerdict::kIcpFailed: return "icp-failed";
    case RefinementVerdict::kUnobservable: return "unobservable";
    case RefinementVerdict::kTooLargeChange: return "too-large-change";
  }
  return "unknown";
}

RefinementResult refine_overlap(const Eigen::Isometry3d& current_T_Aa_Ab, const std::vector<OverlapPairInput>& pairs,
                                const OverlapRefinementConfig& config, const RefinementGates& gates,
                                const std::vector<registration::IcpStage>& stages,
                                const registration::IcpConfig& icp) {
  RefinementResult out;
  out.T_Aa_Ab = current_T_Aa_Ab;
  std::vector<const OverlapPairInput*> agreeing;
  for (const auto& p : pairs) {
    if (p.T_Aa_Sa == nullptr || p.points_Sa == nullptr || p.T_Ab_Sb == nullptr || p.points_Sb == nullptr) continue;
    if (transforms_close(current_T_Aa_Ab, p.pair_T_Aa_Ab, config.pair_agreement_m, config.pair_agreement_rad)) agreeing.push_back(&p);
  }
  out.pairs_agreeing = static_cast<int>(agreeing.size());
  if (agreeing.size() < 2) return out;

  // Evenly over the agreeing pairs, so old and new parts of the overlap both count; a keyframe that is in
  // several pairs enters its cloud once.
  const size_t n = agreeing.size();
  const size_t take = std::min(n, static_cast<size_t>(std::max(2, config.max_keyframes)));
  std::vector<Eigen::Vector3f> src, tgt;  // b's points in A_b, a's points in A_a
  std::set<const Eigen::Isometry3d*> used_a, used_b;
  for (size_t k = 0; k < take; ++k) {
    const OverlapPairInput& p = *agreeing[k * (n - 1) / (take - 1)];
    if (used_a.insert(p.T_Aa_Sa).second) append_points_in_frame(*p.T_Aa_Sa, *p.points_Sa, gates.max_point_range_m, tgt);
    if (used_b.insert(p.T_Ab_Sb).second) append_points_in_frame(*p.T_Ab_Sb, *p.points_Sb, gates.max_point_range_m, src);
  }
  out.keyframes_used = static_cast<int>(std::min(used_a.size(), used_b.size()));
  out.icp = registration::align_coarse_to_fine(src, tgt, current_T_Aa_Ab, stages, icp);
  if (!out.icp.converged || out.icp.inlier_ratio < gates.min_inlier_ratio) {
    out.verdict = RefinementVerdict::kIcpFailed;
    return out;
  }
  if (horizontal_observability(out.icp.information) < gates.min_horizontal_observability) {
    out.verdict = RefinementVerdict::kUnobservable;
    return out;
  }
  const CycleError change = cycle_error(current_T_Aa_Ab, out.icp.T_target_source);
  out.change_m = change.translation_m;
  out.change_rad = change.rotation_rad;
  if (change.translation_m > config.max_translation_m || change.rotation_rad > config.max_rotation_rad) {
    out.verdict = RefinementVerdict::kTooLargeChange;
    return out;
  }
  out.verdict = RefinementVerdict::kAccepted;
  out.T_Aa_Ab = out.icp.T_target_source;
  return out;
}

}  // namespace muitare::server::merge
