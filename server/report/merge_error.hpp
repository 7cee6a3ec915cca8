// How far a merge's estimated transform is from the true one, and whether that makes it a wrong merge.
// Used by every report that has ground truth (simulation runs, hardware-in-loop runs, log replays).
//
// Two judgements (docs/merge.md, "How merges are judged"):
//  - at the start: against T_W_Aa^-1 T_W_Ab, the true poses of the two odometry origins. Wheel odometry
//    drifts (slip, a teammate's shove), so a merge that aligns the maps as they were observed is off by
//    the drift: a correct merge can look wrong.
//  - at the overlap: each agent's drift-absorbing frame W_i(t) = G_i(t) O_i(t)^-1 (G the true base pose
//    in the world, O the odometry pose in A_i, both at time t; W changes only when odometry drifts, not
//    when the robot moves). Where the estimate superimposes a keyframe of b on one of a, the truth is
//    W_a(t_a)^-1 W_b(t_b); the error of a pair is how far the estimate puts b's keyframe from where that
//    truth puts it (metres, at the overlap, not at the frame origin: a small yaw error is not multiplied
//    by the distance to the start) and the rotation between the two; the merge's error is the median
//    pair. A drifted map merged as observed is right; an alias (another room, a quarter turn) is still
//    wrong.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "server/report/run_report.hpp"

namespace muitare::server {

// Merges further off than this are counted as wrong (a different place, e.g. one floor off).
inline constexpr double kWrongMergeTranslationM = 1.5;
inline constexpr double kWrongMergeRotationDeg = 5.0;

inline bool beyond_wrong_merge_thresholds(double trans_err_m, double rot_err_deg) {
  return trans_err_m > kWrongMergeTranslationM || rot_err_deg > kWrongMergeRotationDeg;
}
// A keyframe of b that the estimate places within this of a keyframe of a (3-D, sensor origins) is
// superimposed on it: the pair is part of the overlap as the merge sees it. Below the ~3 m between
// floors, above the ~1 m keyframe spacing.
inline constexpr double kOverlapPairRadiusM = 2.0;

struct MergeError {
  double trans_err_m = 0;  // |t| of T_true^-1 * T_est
  double rot_err_deg = 0;  // rotation angle of the same
  bool wrong = false;      // beyond either threshold above
};

// Both transforms take agent b's frame into agent a's (T_Aa_Ab).
MergeError merge_error(const Eigen::Isometry3d& T_Aa_Ab_true, const Eigen::Isometry3d& T_Aa_Ab_estimate);

// One keyframe of a merged segment, as a judge sees it: where its sensor was in the agent's odometry
// frame, and the agent's drift-absorbing frame W (T_W_A, true world <- odometry frame) at its time.
struct JudgedKeyframe {
  Eigen::Vector3d p_A = Eigen::Vector3d::Zero();
  Eigen::Isometry3d T_W_A = Eigen::Isometry3d::Identity();
};

struct OverlapError {
  MergeError error;  // of the median pair (by translation error); trans_err_m at b's keyframe
  int pairs = 0;     // keyframe pairs the estimate superimposes
};

// The error at the overlap: nullopt when the estimate superimposes no keyframe of b on one of a
// (then only the start judgement is possible).
std::optional<OverlapError> merge_error_at_overlap(const Eigen::Isometry3d& T_Aa_Ab_estimate,
                                                   const std::vector<JudgedKeyframe>& keyframes_a,
                                                   const std::vector<JudgedKeyframe>& keyframes_b);

// Both judgements of one merge (or candidate); either may be unknown.
struct MergeJudgement {
  std::optional<OverlapError> overlap;
  std::optional<MergeError> start;
  // The judgement that counts: at the overlap when known, else at the start, else nullptr.
  const MergeError* primary() const { return overlap ? &overlap->error : start ? &*start : nullptr; }
  const char* judged() const { return overlap ? "overlap" : start ? "start" : "none"; }
};

MergeJudgement judge_merge(const Eigen::Isometry3d& T_Aa_Ab_estimate,
                           const std::optional<Eigen::Isometry3d>& T_Aa_Ab_true_start,
                           const std::vector<JudgedKeyframe>& keyframes_a,
                           const std::vector<JudgedKeyframe>& keyframes_b);

// A transform of one agent session over time, as a judge samples it: its drift-absorbing frame W(t)
// (simulation runs, where the truth is at hand) or its odometry pose O(t) (processes and replays, which
// learn the truth only at the end). Bounded: a sample closer than min_spacing_s to the previous one is
// dropped, at most max_samples are kept (later ones dropped and counted).
class PoseTrack {
 public:
  struct Sample {
    double t_s = 0;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  };
  explicit PoseTrack(double min_spacing_s = 0.2, size_t max_samples = 50'000)
      : min_spacing_s_(min_spacing_s), max_samples_(max_samples) {}
  void add(double t_s, const Eigen::Isometry3d& T);
  // The sample nearest in time (its own time with it); nullopt when empty.
  std::optional<Sample> nearest(double t_s) const;
  // Every sample within half_width_s of t_s (in time order).
  std::vector<Sample> window(double t_s, double half_width_s) const;
  std::optional<Eigen::Isometry3d> at(double t_s) const {
    const auto s = nearest(t_s);
    return s ? std::optional<Eigen::Isometry3d>(s->T) : std::nullopt;
  }
  size_t size() const { return samples_.size(); }
  size_t dropped() const { return dropped_; }

 private:
  double min_spacing_s_;
  size_t max_samples_;
  size_t dropped_ = 0;
  std::vector<Sample> samples_;  // increasing time
};

// W = G O^-1 from the true base pose and the odometry base pose at the same time.
inline Eigen::Isometry3d drift_frame(const Eigen::Isometry3d& T_W_B_true, const Eigen::Isometry3d& T_A_B_odometry) {
  return T_W_B_true * T_A_B_odometry.inverse();
}

// The median of several samples of one W (x, y, z and yaw each; roll and pitch dropped: ground robots'
// odometry frames share the world's vertical). A judge that pairs G and O a few tens of milliseconds
// apart while the robot turns gets W turned by the yaw turned in between (1 rad/s, 50 ms: 3 degrees),
// either way; the median over a few seconds cancels that and still follows a shove within the window.
// nullopt when empty.
std::optional<Eigen::Isometry3d> median_drift_frame(const std::vector<Eigen::Isometry3d>& samples);

// How far apart W samples of one keyframe may be in time (seconds either side).
inline constexpr double kDriftFrameWindowS = 2.0;

// Appends `merge` to the report with its errors when known (else the errors stay null), and counts it
// when the primary judgement says wrong.
void add_merge(RunReport& report, MergeRecord merge, const MergeJudgement& judgement);
// The start judgement only (no keyframes known).
void add_merge(RunReport& report, MergeRecord merge, const Eigen::Isometry3d& T_Aa_Ab_estimate,
               const std::optional<Eigen::Isometry3d>& T_Aa_Ab_true);

}  // namespace muitare::server
