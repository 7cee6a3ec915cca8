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
// Turns do not produce the room next door (the same room shifted, not turned), nor any alias whose
// overlap spans two rooms (a two-room overlap turned about its centre lands on walls nowhere): those
// competitors are *places*, the other places the overlap's keyframes look like (the uniqueness test's
// "somewhere else", MergeConfig::ambiguity_radius_m). Each such alternative match implies a transform;
// alternatives that agree are grouped (group_place_alternatives) and the caller forms each group's clouds
// (the keyframes that transform puts together) as a competitor start, judged like a turn.
// Pure: clouds, scans and transforms in, a result out.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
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
  bool realign_own = true;        // T itself re-aligned by the competitors' ICP before it is judged
  // Place competitors (0: none): at most this many groups of alternative matches, each judged as a
  // competitor. An alternative counts when its descriptor distance is below place_max_distance (a
  // plausible match, looser than MergeConfig::match_distance: the room next door matched the overlap's
  // keyframes at 0.29-0.43); alternatives whose transforms agree within place_group_translation_m /
  // place_group_rotation_rad (IsMatchValid's tolerances) are one group.
  int max_place_competitors = 2;
  double place_max_distance = 0.45;
  double place_group_translation_m = 2.0;
  double place_group_rotation_rad = 0.2;
  // A place competitor's clouds: the keyframes its transform puts within this of one another (3-D),
  // among the overlap's keyframes of either side and their partners (a single match's transform is
  // a metre and some degrees off: wider than a merged overlap's co-location radius).
  double place_colocated_radius_m = 3.0;
};

// One alternative match: the transform T_Aa_Ab it implies and its descriptor distance.
struct PlaceAlternative {
  Eigen::Isometry3d T_Aa_Ab = Eigen::Isometry3d::Identity();
  double distance = 1.0;
};

// Alternatives that agree on the transform; T_Aa_Ab is the best (lowest distance) member's.
struct PlaceAlternativeGroup {
  Eigen::Isometry3d T_Aa_Ab = Eigen::Isometry3d::Identity();
  int votes = 0;
  double best_distance = 1.0;
};

// Groups the alternatives below config.place_max_distance by transform (greedily, best distance first),
// drops groups that are T itself (same_translation_m / same_rotation_rad), and returns at most
// config.max_place_competitors, most votes first (ties: better distance). Non-finite ones are ignored.
std::vector<PlaceAlternativeGroup> group_place_alternatives(const std::vector<PlaceAlternative>& alternatives,
                                                            const Eigen::Isometry3d& T_Aa_Ab, const AmbiguityConfig& config);

// A competitor formed by the caller (a place): its ICP starts from T_Aa_Ab over its own clouds.
struct CompetitorStart {
  Eigen::Isometry3d T_Aa_Ab = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3f> source_Ab, target_Aa;
  int votes = 0;
};

struct AmbiguityCompetitor {
  enum class Kind : uint8_t { kTurn, kPlace };
  Kind kind = Kind::kTurn;
  double turn_deg = 0;  // kTurn: the turn of T it started from
  int votes = 0;        // kPlace: alternative matches of its group
  Eigen::Isometry3d T_Aa_Ab = Eigen::Isometry3d::Identity();  // after its ICP
  bool fits = false;          // converged, inliers, observed enough, not T itself
  double inlier_ratio = 0;
  FreeSpaceResult free_space;
};

struct AmbiguityResult {
  bool judged = false;     // T's own free space observed enough (else nothing is said: not ambiguous)
  bool ambiguous = false;  // some competitor (turn or place) fits and is about as consistent as T
  FreeSpaceResult own;     // T's free-space figures (of own_T_Aa_Ab)
  Eigen::Isometry3d own_T_Aa_Ab = Eigen::Isometry3d::Identity();  // T as judged (re-aligned when realign_own)
  double best_competitor_share = 1.0;  // the lowest violation share of a fitting competitor (1 if none)
  std::vector<AmbiguityCompetitor> competitors;
};

// source_Ab / target_Aa: the overlap's clouds (b's keyframes in A_b, a's in A_a), as the merge's ICP uses
// them; scans_a / scans_b: everything each segment has scanned; centre_Ab: the overlap's centre in A_b
// (b's overlap keyframes' mean position), the pivot of the turns. own_free_space: T's own free-space
// figures over the same scans when the caller has just computed them (the merge decision has), else
// nullptr and they are computed here. places: place competitors (after the turns in `competitors`).
AmbiguityResult judge_ambiguity(const std::vector<Eigen::Vector3f>& source_Ab, const std::vector<Eigen::Vector3f>& target_Aa,
                                const std::vector<ScanRef>& scans_a, const std::vector<ScanRef>& scans_b,
                                const Eigen::Isometry3d& T_Aa_Ab, const Eigen::Vector3d& centre_Ab,
                                const AmbiguityConfig& config, const FreeSpaceConfig& free_space,
                                const std::vector<registration::IcpStage>& stages, const registration::IcpConfig& icp,
                                const FreeSpaceResult* own_free_space = nullptr,
                                const std::vector<CompetitorStart>& places = {});

}  // namespace muitare::server::merge
