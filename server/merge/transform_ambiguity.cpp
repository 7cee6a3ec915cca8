#include "server/merge/transform_ambiguity.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "server/merge/submap_graph.hpp"

namespace muitare::server::merge {

std::vector<PlaceAlternativeGroup> group_place_alternatives(const std::vector<PlaceAlternative>& alternatives,
                                                            const Eigen::Isometry3d& T_Aa_Ab, const AmbiguityConfig& config) {
  std::vector<PlaceAlternativeGroup> groups;
  if (config.max_place_competitors <= 0 || !T_Aa_Ab.matrix().allFinite()) return groups;
  std::vector<const PlaceAlternative*> sorted;
  for (const auto& a : alternatives) {
    if (a.T_Aa_Ab.matrix().allFinite() && std::isfinite(a.distance) && a.distance < config.place_max_distance) sorted.push_back(&a);
  }
  // Best first, so each group's transform is its best match's; stable for equal distances (deterministic).
  std::stable_sort(sorted.begin(), sorted.end(), [](const auto* x, const auto* y) { return x->distance < y->distance; });
  for (const auto* a : sorted) {
    if (transforms_close(T_Aa_Ab, a->T_Aa_Ab, config.same_translation_m, config.same_rotation_rad)) continue;
    auto g = std::find_if(groups.begin(), groups.end(), [&](const PlaceAlternativeGroup& x) {
      return transforms_close(x.T_Aa_Ab, a->T_Aa_Ab, config.place_group_translation_m, config.place_group_rotation_rad);
    });
    if (g == groups.end()) {
      groups.push_back(PlaceAlternativeGroup{a->T_Aa_Ab, 1, a->distance});
    } else {
      ++g->votes;
    }
  }
  std::stable_sort(groups.begin(), groups.end(), [](const auto& x, const auto& y) {
    return x.votes != y.votes ? x.votes > y.votes : x.best_distance < y.best_distance;
  });
  if (groups.size() > static_cast<size_t>(config.max_place_competitors)) groups.resize(static_cast<size_t>(config.max_place_competitors));
  return groups;
}

AmbiguityResult judge_ambiguity(const std::vector<Eigen::Vector3f>& source_Ab, const std::vector<Eigen::Vector3f>& target_Aa,
                                const std::vector<ScanRef>& scans_a, const std::vector<ScanRef>& scans_b,
                                const Eigen::Isometry3d& T_Aa_Ab, const Eigen::Vector3d& centre_Ab,
                                const AmbiguityConfig& config, const FreeSpaceConfig& free_space,
                                const std::vector<registration::IcpStage>& stages, const registration::IcpConfig& icp,
                                const FreeSpaceResult* own_free_space, const std::vector<CompetitorStart>& places) {
  AmbiguityResult out;
  if (!config.enabled || (config.turns < 2 && places.empty()) || !T_Aa_Ab.matrix().allFinite() || !centre_Ab.allFinite() ||
      source_Ab.empty() || target_Aa.empty()) {
    return out;
  }
  // T re-aligned by the same ICP as its competitors, so that all are judged at their best fit.
  Eigen::Isometry3d T_judged = T_Aa_Ab;
  if (config.realign_own) {
    const registration::IcpResult r = registration::align_coarse_to_fine(source_Ab, target_Aa, T_Aa_Ab, stages, icp);
    if (r.converged && r.inlier_ratio >= config.min_inlier_ratio && r.T_target_source.matrix().allFinite()) {
      T_judged = r.T_target_source;
    }
  }
  out.own_T_Aa_Ab = T_judged;
  out.own = own_free_space != nullptr && !config.realign_own ? *own_free_space
                                                             : check_free_space_both(scans_a, scans_b, T_judged, free_space);
  if (out.own.observed < config.min_observed) return out;
  out.judged = true;
  const double own_share = out.own.violation_share();
  const double plausible_below = std::max(own_share * config.min_ratio, own_share + config.min_margin);
  // One competitor: its ICP from `start` over its clouds, judged against T's share.
  auto judge = [&](AmbiguityCompetitor comp, const std::vector<Eigen::Vector3f>& src, const std::vector<Eigen::Vector3f>& tgt,
                   const Eigen::Isometry3d& start) {
    if (!src.empty() && !tgt.empty() && start.matrix().allFinite()) {
      const registration::IcpResult r = registration::align_coarse_to_fine(src, tgt, start, stages, icp);
      comp.T_Aa_Ab = r.T_target_source;
      comp.inlier_ratio = r.inlier_ratio;
      // (A competitor the ICP moved back onto T is T.)
      if (r.converged && r.inlier_ratio >= config.min_inlier_ratio && r.T_target_source.matrix().allFinite() &&
          !transforms_close(T_judged, r.T_target_source, config.same_translation_m, config.same_rotation_rad)) {
        comp.free_space = check_free_space_both(scans_a, scans_b, r.T_target_source, free_space);
        comp.fits = comp.free_space.observed >= config.min_observed;
      }
    } else {
      comp.T_Aa_Ab = start;
    }
    if (comp.fits) {
      const double share = comp.free_space.violation_share();
      out.best_competitor_share = std::min(out.best_competitor_share, share);
      if (share < plausible_below) out.ambiguous = true;
    }
    out.competitors.push_back(comp);
  };
  for (int k = 1; k < config.turns; ++k) {
    // T turned about the overlap's centre: b's overlap stays where T put it, its heading changes.
    const double angle = 2.0 * std::numbers::pi * k / config.turns;
    const Eigen::Isometry3d turn = Eigen::Translation3d(centre_Ab) * Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()) *
                                   Eigen::Translation3d(-centre_Ab);
    AmbiguityCompetitor comp;
    comp.turn_deg = 360.0 * k / config.turns;
    judge(comp, source_Ab, target_Aa, T_judged * turn);
  }
  for (const auto& place : places) {
    AmbiguityCompetitor comp;
    comp.kind = AmbiguityCompetitor::Kind::kPlace;
    comp.votes = place.votes;
    judge(comp, place.source_Ab, place.target_Aa, place.T_Aa_Ab);
  }
  return out;
}

}  // namespace muitare::server::merge
