#include "server/merge/sequence_matching.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace muitare::server::merge {

double MatchedSequence::descriptor_sq_sum() const {
  double s = 0;
  for (const auto& p : pairs) s += p.distance * p.distance;
  return s;
}

bool extends(const MatchedSequence& s, const KeyframeMatch& m, int max_gap) {
  if (s.pairs.empty()) return false;
  const auto& last = s.pairs.back();
  if (m.query_index <= last.query_index) return false;
  const auto dq = static_cast<long>(m.query_index - last.query_index);
  if (dq > max_gap + 1) return false;
  const long dt = static_cast<long>(m.target_index) - static_cast<long>(last.target_index);
  if (std::abs(dt) > max_gap + 1) return false;
  // Consistent order: once the direction is known the target side may pause (dt = 0) but not turn back.
  if (s.direction > 0 && dt < 0) return false;
  if (s.direction < 0 && dt > 0) return false;
  return true;
}

const MatchedSequence& SequenceTracker::add(const KeyframeMatch& m) {
  // Drop sequences that can no longer be extended (their last query keyframe is too old).
  std::erase_if(open_, [&](const MatchedSequence& s) {
    return m.query_index > s.pairs.back().query_index + static_cast<size_t>(max_gap_) + 1;
  });
  MatchedSequence* best = nullptr;
  for (auto& s : open_) {
    if (extends(s, m, max_gap_) && (best == nullptr || s.length() > best->length())) best = &s;
  }
  if (best == nullptr) {
    open_.push_back(MatchedSequence{{m}, 0});
    return open_.back();
  }
  const long dt = static_cast<long>(m.target_index) - static_cast<long>(best->pairs.back().target_index);
  if (best->direction == 0 && dt != 0) best->direction = dt > 0 ? 1 : -1;
  best->pairs.push_back(m);
  return *best;
}

std::vector<const MatchedSequence*> SequenceTracker::open_at(size_t query_index) const {
  std::vector<const MatchedSequence*> out;
  for (const auto& s : open_) {
    const size_t last = s.pairs.back().query_index;
    if (query_index > last && query_index <= last + static_cast<size_t>(max_gap_) + 1) out.push_back(&s);
  }
  return out;
}

void SequenceTracker::erase_ending_with(const KeyframeMatch& last) {
  std::erase_if(open_, [&](const MatchedSequence& s) {
    return s.pairs.back().query_index == last.query_index && s.pairs.back().target_index == last.target_index;
  });
}

Eigen::Isometry3d pair_transform(const Eigen::Isometry3d& T_Aq_Sq, const Eigen::Isometry3d& T_At_St, double yaw_rad) {
  Eigen::Isometry3d T_St_Sq = Eigen::Isometry3d::Identity();
  T_St_Sq.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T_At_St * T_St_Sq * T_Aq_Sq.inverse();
}

double yaw_of(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d x = T.linear() * Eigen::Vector3d::UnitX();
  return std::atan2(x.y(), x.x());
}

namespace {
double wrap(double a) {
  while (a > std::numbers::pi) a -= 2 * std::numbers::pi;
  while (a < -std::numbers::pi) a += 2 * std::numbers::pi;
  return a;
}
}  // namespace

bool is_match_valid(const std::vector<Eigen::Isometry3d>& pair_T, double query_path_m, double target_path_m,
                    double translation_tolerance_m, double yaw_tolerance_rad, double height_tolerance_m) {
  if (pair_T.empty()) return false;
  for (const auto& T : pair_T) {
    if (!T.matrix().allFinite()) return false;
  }
  // Reference: the median pair (by query order), robust to one bad pair at either end.
  const Eigen::Isometry3d& ref = pair_T[pair_T.size() / 2];
  const double ref_yaw = yaw_of(ref);
  size_t agree = 0;
  for (const auto& T : pair_T) {
    const bool yaw_ok = std::abs(wrap(yaw_of(T) - ref_yaw)) <= yaw_tolerance_rad;
    const bool t_ok = (T.translation() - ref.translation()).head<2>().norm() <= translation_tolerance_m;
    if (yaw_ok && t_ok) ++agree;
  }
  // Heights: every pair (not 3 in 4: one floor-aliased pair is enough to doubt the whole sequence).
  for (const auto& T : pair_T) {
    if (std::abs(T.translation().z() - ref.translation().z()) > height_tolerance_m) return false;
  }
  // All but at most one pair in four must agree.
  if (4 * agree < 3 * pair_T.size()) return false;
  // Both sides cover the same stretch of space: travelled distances must be comparable.
  const double longer = std::max(query_path_m, target_path_m);
  const double shorter = std::min(query_path_m, target_path_m);
  if (longer > 2.0 * translation_tolerance_m && shorter < 0.4 * longer) return false;
  return true;
}

}  // namespace muitare::server::merge
