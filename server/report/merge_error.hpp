// How far a merge's estimated transform is from the true one, and whether that makes it a wrong merge.
// Used by every report that has ground truth (simulation runs, hardware-in-loop runs).
#pragma once

#include <Eigen/Geometry>
#include <optional>

#include "server/report/run_report.hpp"

namespace muitare::server {

// Merges further off than this are counted as wrong (a different place, e.g. one floor off).
inline constexpr double kWrongMergeTranslationM = 1.5;
inline constexpr double kWrongMergeRotationDeg = 5.0;

struct MergeError {
  double trans_err_m = 0;  // |t| of T_true^-1 * T_est
  double rot_err_deg = 0;  // rotation angle of the same
  bool wrong = false;      // beyond either threshold above
};

// Both transforms take agent b's frame into agent a's (T_Aa_Ab).
MergeError merge_error(const Eigen::Isometry3d& T_Aa_Ab_true, const Eigen::Isometry3d& T_Aa_Ab_estimate);

// Appends `merge` to the report with its error against the truth when the truth is known (else the
// errors stay null), and counts it when it is wrong.
void add_merge(RunReport& report, MergeRecord merge, const Eigen::Isometry3d& T_Aa_Ab_estimate,
               const std::optional<Eigen::Isometry3d>& T_Aa_Ab_true);

}  // namespace muitare::server
