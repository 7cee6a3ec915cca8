// Sequence matching (AutoMerge-style data association): single keyframe matches between a query segment
// and a target segment are chained into sequences of consecutive keyframes in consistent order; the
// overlap length L_ij is the number of pairs. IsMatchValid removes sequences whose pairs disagree on the
// relative transform (implausible geometry) or whose two sides travelled very different distances.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <limits>
#include <vector>

namespace muitare::server::merge {

// One place-recognition match: keyframe query_index of the query segment looks like keyframe
// target_index of the target segment, with Scan Context distance and yaw (of T_Starget_Squery).
struct KeyframeMatch {
  size_t query_index = 0;
  size_t target_index = 0;
  double distance = 1.0;
  double yaw_rad = 0;
  // Best Scan Context distance of the query keyframe to the target segment at another place (farther than
  // MergeConfig::ambiguity_radius_m from target_index): close to `distance` means the match is not unique.
  double alternative_distance = 1.0;
};

struct MatchedSequence {
  std::vector<KeyframeMatch> pairs;  // increasing query_index
  int direction = 0;                 // +1 target indices increase, -1 decrease, 0 not yet known
  double descriptor_sq_sum() const;  // ||F_i - F_j||^2 of eq. 1: sum of squared pair distances
  int length() const { return static_cast<int>(pairs.size()); }
};

// Chains matches of one (query segment, target segment) pair. Feed matches in increasing query_index.
class SequenceTracker {
 public:
  explicit SequenceTracker(int max_gap) : max_gap_(max_gap) {}
  // Adds a match; returns the sequence it now belongs to (a new one of length 1 when nothing fits).
  const MatchedSequence& add(const KeyframeMatch& m);
  // The open sequences whose last pair is recent enough (query_index within max_gap + 1 of `query_index`).
  std::vector<const MatchedSequence*> open_at(size_t query_index) const;
  void erase_ending_with(const KeyframeMatch& last);  // removes the sequence ending with this pair

 private:
  int max_gap_;
  std::vector<MatchedSequence> open_;
};

// Consecutive in consistent order: may `m` extend `s`?
bool extends(const MatchedSequence& s, const KeyframeMatch& m, int max_gap);

// T_Atarget_Aquery implied by one pair: the two sensors coincide up to the descriptor yaw.
Eigen::Isometry3d pair_transform(const Eigen::Isometry3d& T_Aq_Sq, const Eigen::Isometry3d& T_At_St, double yaw_rad);

// IsMatchValid. pair_T: pair_transform() of every pair; query_path / target_path: odometry distance
// travelled between the first and last pair on each side.
// height_tolerance_m: every pair's implied height (z of T) must lie this close to the median pair's: the
// odometry's z is good to centimetres, so pairs that disagree by a floor (3.2 m in the garage; one side on
// a ramp, the other on a flat floor) are not one place, however alike Scan Context (heights relative to
// the sensor) finds them.
bool is_match_valid(const std::vector<Eigen::Isometry3d>& pair_T, double query_path_m, double target_path_m,
                    double translation_tolerance_m, double yaw_tolerance_rad,
                    double height_tolerance_m = std::numeric_limits<double>::infinity());

// The yaw-only part of a transform (rotation about z), radians.
double yaw_of(const Eigen::Isometry3d& T);

}  // namespace muitare::server::merge
