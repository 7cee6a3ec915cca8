// Is a candidate transform the only one the data supports? In a world of repeated structure (identical
// square rooms, a pillar grid, floors alike) the overlap's clouds also fit a turned copy of themselves,
// and a wrong place fits about as well as the right one: every local gate (descriptor distances, ICP
// inliers, contradictions, free space over the overlap) then passes for the alias as for the truth. What
// differs is *relative*: under the true T the data fits clearly better than under its alternatives (the
// doors, the crates, the openings line up only once), under an alias no alternative is clearly worse (the
// parts that differ are misplaced under all of them). So the test compares T with competitors on the same
// data: the overlap clouds re-aligned by ICP from T turned by a quarter, half and three quarters of a
// turn about the overlap's centre (the turns a man-made place repeats), each judged by free-space
// consistency over everything both segments have scanned (free_space_check.hpp). T is unambiguous when
// every competitor that fits (ICP converged, inliers) violates free space clearly more often than T.
// Pure: clouds, scans and a transform in, a result out.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "server/merge/free_space_check.hpp"
#include "server/registration/icp.hpp"

namespace muitare::server::merge {

struct AmbiguityConfig {
  bool enabled = true;
  int turns = 4;  // competitors: T turned by k / turns of a full turn, k = 1 .. turns - 1
  // A competitor is as plausible as T when its free-space violation share is below
  //   max(T's share * min_ratio, T's share + min_margin)
  // (both: a share of 0.5 % against 1 % is noise, 1 % against 4 % is not).
  double min_ratio = 2.0;
  double min_margin = 0.01;
  // A competitor the ICP moved back to within this of T is T itself (the place has no turned fit).
  double same_translation_m = 1.0;
  double same_rotation_rad = 0.2;
  double min_inlier_ratio = 0.5;  // a competitor whose ICP does not reach this does not fit
  int min_observed = 200;         // free-space points needed to judge T or a competitor
};

struct AmbiguityCompetitor {
  double turn_deg = 0;  // the turn of T it started from
  Eigen::Isometry3d T_Aa_Ab = Eigen::Isometry3d::Identity();  // after its ICP
  bool fits = false;          // converged, inliers, observed enough, not T itself
  double inlier_ratio = 0;
  FreeSpaceResult free_space;
};

struct AmbiguityResult {
  bool judged = false;     // T's own free space observed enough (else nothing is said: not ambiguous)
  bool ambiguous = false;  // some competitor fits and is about as consistent as T
  FreeSpaceResult own;     // T's free-space figures
  double best_competitor_share = 1.0;  // the lowest violation share of a fitting competitor (1 if none)
  std::vector<AmbiguityCompetitor> competitors;
};

// source_Ab / target_Aa: the overlap's clouds (b's keyframes in A_b, a's in A_a), as the merge's ICP uses
// them; scans_a / scans_b: everything each segment has scanned; centre_Ab: the overlap's centre in A_b
// (b's overlap keyframes' mean position), the pivot of the turns. own_free_space: T's own free-space
// figures over the same scans when the caller has just computed them (the merge decision has), else
// nullptr and they are computed here.
AmbiguityResult judge_ambiguity(const std::vector<Eigen::Vector3f>& source_Ab, const std::vector<Eigen::Vector3f>& target_Aa,
                                const std::vector<ScanRef>& scans_a, const std::vector<ScanRef>& scans_b,
                                const Eigen::Isometry3d& T_Aa_Ab, const Eigen::Vector3d& centre_Ab,
                                const AmbiguityConfig& config, const FreeSpaceConfig& free_space,
                                const std::vector<registration::IcpStage>& stages, const registration::IcpConfig& icp,
                                const FreeSpaceResult* own_free_space = nullptr);

}  // namespace muitare::server::merge
