#include "server/merge/transform_ambiguity.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "server/merge/submap_graph.hpp"

namespace muitare::server::merge {

AmbiguityResult judge_ambiguity(const std::vector<Eigen::Vector3f>& source_Ab, const std::vector<Eigen::Vector3f>& target_Aa,
                                const std::vector<ScanRef>& scans_a, const std::vector<ScanRef>& scans_b,
                                const Eigen::Isometry3d& T_Aa_Ab, const Eigen::Vector3d& centre_Ab,
                                const AmbiguityConfig& config, const FreeSpaceConfig& free_space,
                                const std::vector<registration::IcpStage>& stages, const registration::IcpConfig& icp,
                                const FreeSpaceResult* own_free_space) {
  AmbiguityResult out;
  if (!config.enabled || config.turns < 2 || !T_Aa_Ab.matrix().allFinite() || !centre_Ab.allFinite() ||
      source_Ab.empty() || target_Aa.empty()) {
    return out;
  }
  out.own = own_free_space != nullptr ? *own_free_space : check_free_space_both(scans_a, scans_b, T_Aa_Ab, free_space);
  if (out.own.observed < config.min_observed) return out;
  out.judged = true;
  const double own_share = out.own.violation_share();
  const double plausible_below = std::max(own_share * config.min_ratio, own_share + config.min_margin);
  for (int k = 1; k < config.turns; ++k) {
    // T turned about the overlap's centre: b's overlap stays where T put it, its heading changes.
    const double angle = 2.0 * std::numbers::pi * k / config.turns;
    const Eigen::Isometry3d turn = Eigen::Translation3d(centre_Ab) * Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()) *
                                   Eigen::Translation3d(-centre_Ab);
    AmbiguityCompetitor comp;
    comp.turn_deg = 360.0 * k / config.turns;
    const registration::IcpResult r = registration::align_coarse_to_fine(source_Ab, target_Aa, T_Aa_Ab * turn, stages, icp);
    comp.T_Aa_Ab = r.T_target_source;
    comp.inlier_ratio = r.inlier_ratio;
    const CycleError from_T = cycle_error(T_Aa_Ab, r.T_target_source);  // a competitor moved back onto T is T
    if (r.converged && r.inlier_ratio >= config.min_inlier_ratio && r.T_target_source.matrix().allFinite() &&
        !(from_T.translation_m <= config.same_translation_m && std::abs(from_T.rotation_rad) <= config.same_rotation_rad)) {
      comp.free_space = check_free_space_both(scans_a, scans_b, r.T_target_source, free_space);
      comp.fits = comp.free_space.observed >= config.min_observed;
    }
    if (comp.fits) {
      const double share = comp.free_space.violation_share();
      out.best_competitor_share = std::min(out.best_competitor_share, share);
      if (share < plausible_below) out.ambiguous = true;
    }
    out.competitors.push_back(comp);
  }
  return out;
}

}  // namespace muitare::server::merge
