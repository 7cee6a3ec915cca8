#include "server/report/merge_error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace muitare::server {

MergeError merge_error(const Eigen::Isometry3d& T_Aa_Ab_true, const Eigen::Isometry3d& T_Aa_Ab_estimate) {
  const Eigen::Isometry3d E = T_Aa_Ab_true.inverse() * T_Aa_Ab_estimate;
  MergeError e;
  e.trans_err_m = E.translation().norm();
  e.rot_err_deg = Eigen::AngleAxisd(E.rotation()).angle() * 180.0 / M_PI;
  e.wrong = beyond_wrong_merge_thresholds(e.trans_err_m, e.rot_err_deg);
  return e;
}

std::optional<OverlapError> merge_error_at_overlap(const Eigen::Isometry3d& T_Aa_Ab_estimate,
                                                   const std::vector<JudgedKeyframe>& keyframes_a,
                                                   const std::vector<JudgedKeyframe>& keyframes_b) {
  // Each keyframe of b with the nearest keyframe of a where the estimate puts it (brute force: a few
  // hundred keyframes per segment, judged once per merge at report time).
  std::vector<MergeError> errors;
  for (const JudgedKeyframe& kb : keyframes_b) {
    if (!kb.p_A.allFinite() || !kb.T_W_A.matrix().allFinite()) continue;
    const Eigen::Vector3d q = T_Aa_Ab_estimate * kb.p_A;
    const JudgedKeyframe* best = nullptr;
    double best_d = kOverlapPairRadiusM;
    for (const JudgedKeyframe& ka : keyframes_a) {
      if (!ka.T_W_A.matrix().allFinite()) continue;
      const double d = (ka.p_A - q).norm();
      if (d <= best_d) {
        best_d = d;
        best = &ka;
      }
    }
    if (best != nullptr) {
      const Eigen::Isometry3d T_true = best->T_W_A.inverse() * kb.T_W_A;
      MergeError e = merge_error(T_true, T_Aa_Ab_estimate);
      e.trans_err_m = (T_Aa_Ab_estimate * kb.p_A - T_true * kb.p_A).norm();
      e.wrong = beyond_wrong_merge_thresholds(e.trans_err_m, e.rot_err_deg);
      errors.push_back(e);
    }
  }
  if (errors.empty()) return std::nullopt;
  // The median pair: half of the places the merge superimposes are truly at most this far apart, so a
  // few keyframes taken before a shove (another W) neither hide an alias nor condemn a right merge.
  const auto mid = errors.begin() + static_cast<std::ptrdiff_t>(errors.size() / 2);
  std::nth_element(errors.begin(), mid, errors.end(),
                   [](const MergeError& x, const MergeError& y) { return x.trans_err_m < y.trans_err_m; });
  return OverlapError{*mid, static_cast<int>(errors.size())};
}

MergeJudgement judge_merge(const Eigen::Isometry3d& T_Aa_Ab_estimate,
                           const std::optional<Eigen::Isometry3d>& T_Aa_Ab_true_start,
                           const std::vector<JudgedKeyframe>& keyframes_a,
                           const std::vector<JudgedKeyframe>& keyframes_b) {
  MergeJudgement j;
  if (T_Aa_Ab_true_start) j.start = merge_error(*T_Aa_Ab_true_start, T_Aa_Ab_estimate);
  j.overlap = merge_error_at_overlap(T_Aa_Ab_estimate, keyframes_a, keyframes_b);
  return j;
}

void PoseTrack::add(double t_s, const Eigen::Isometry3d& T) {
  if (!std::isfinite(t_s) || !T.matrix().allFinite()) {
    ++dropped_;
    return;
  }
  if (!samples_.empty() && t_s < samples_.back().t_s + min_spacing_s_) return;
  if (samples_.size() >= max_samples_) {
    ++dropped_;
    return;
  }
  samples_.push_back({t_s, T});
}

std::optional<PoseTrack::Sample> PoseTrack::nearest(double t_s) const {
  if (samples_.empty()) return std::nullopt;
  const auto hi = std::lower_bound(samples_.begin(), samples_.end(), t_s,
                                   [](const Sample& s, double t) { return s.t_s < t; });
  if (hi == samples_.begin()) return *hi;
  if (hi == samples_.end()) return samples_.back();
  const auto lo = hi - 1;
  return (t_s - lo->t_s <= hi->t_s - t_s) ? *lo : *hi;
}

std::vector<PoseTrack::Sample> PoseTrack::window(double t_s, double half_width_s) const {
  const auto lo = std::lower_bound(samples_.begin(), samples_.end(), t_s - half_width_s,
                                   [](const Sample& s, double t) { return s.t_s < t; });
  std::vector<Sample> out;
  for (auto it = lo; it != samples_.end() && it->t_s <= t_s + half_width_s; ++it) out.push_back(*it);
  return out;
}

std::optional<Eigen::Isometry3d> median_drift_frame(const std::vector<Eigen::Isometry3d>& samples) {
  if (samples.empty()) return std::nullopt;
  auto median = [](std::vector<double> v) {
    const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
  };
  auto yaw_of = [](const Eigen::Isometry3d& T) {
    const Eigen::Vector3d x = T.linear().col(0);
    return std::atan2(x.y(), x.x());
  };
  // Yaw as offsets from the first sample's, so the median does not straddle +-pi.
  const double yaw0 = yaw_of(samples.front());
  std::vector<double> x, y, z, dyaw;
  for (const auto& T : samples) {
    x.push_back(T.translation().x());
    y.push_back(T.translation().y());
    z.push_back(T.translation().z());
    dyaw.push_back(std::remainder(yaw_of(T) - yaw0, 2 * M_PI));
  }
  Eigen::Isometry3d W = Eigen::Isometry3d::Identity();
  W.linear() = Eigen::AngleAxisd(yaw0 + median(dyaw), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  W.translation() = Eigen::Vector3d(median(x), median(y), median(z));
  return W;
}

void add_merge(RunReport& report, MergeRecord merge, const MergeJudgement& judgement) {
  if (judgement.start) {
    merge.trans_err_start_m = judgement.start->trans_err_m;
    merge.rot_err_start_deg = judgement.start->rot_err_deg;
  }
  if (const MergeError* e = judgement.primary()) {
    merge.trans_err_m = e->trans_err_m;
    merge.rot_err_deg = e->rot_err_deg;
    merge.wrong = e->wrong;
    merge.judged = judgement.judged();
  }
  if (merge.wrong) ++report.wrong_merges;
  report.merges.push_back(std::move(merge));
}

void add_merge(RunReport& report, MergeRecord merge, const Eigen::Isometry3d& T_Aa_Ab_estimate,
               const std::optional<Eigen::Isometry3d>& T_Aa_Ab_true) {
  add_merge(report, std::move(merge), judge_merge(T_Aa_Ab_estimate, T_Aa_Ab_true, {}, {}));
}

}  // namespace muitare::server
