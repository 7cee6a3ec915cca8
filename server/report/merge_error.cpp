#include "server/report/merge_error.hpp"

#include <cmath>
#include <utility>

namespace muitare::server {

MergeError merge_error(const Eigen::Isometry3d& T_Aa_Ab_true, const Eigen::Isometry3d& T_Aa_Ab_estimate) {
  const Eigen::Isometry3d E = T_Aa_Ab_true.inverse() * T_Aa_Ab_estimate;
  MergeError e;
  e.trans_err_m = E.translation().norm();
  e.rot_err_deg = Eigen::AngleAxisd(E.rotation()).angle() * 180.0 / M_PI;
  e.wrong = e.trans_err_m > kWrongMergeTranslationM || e.rot_err_deg > kWrongMergeRotationDeg;
  return e;
}

void add_merge(RunReport& report, MergeRecord merge, const Eigen::Isometry3d& T_Aa_Ab_estimate,
               const std::optional<Eigen::Isometry3d>& T_Aa_Ab_true) {
  if (T_Aa_Ab_true) {
    const MergeError e = merge_error(*T_Aa_Ab_true, T_Aa_Ab_estimate);
    merge.trans_err_m = e.trans_err_m;
    merge.rot_err_deg = e.rot_err_deg;
    merge.wrong = e.wrong;
  }
  if (merge.wrong) ++report.wrong_merges;
  report.merges.push_back(std::move(merge));
}

}  // namespace muitare::server
