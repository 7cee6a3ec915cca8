#include "server/report/merge_error.hpp"

#include <cmath>

namespace muitare::server {

MergeError merge_error(const Eigen::Isometry3d& T_Aa_Ab_true, const Eigen::Isometry3d& T_Aa_Ab_estimate) {
  const Eigen::Isometry3d E = T_Aa_Ab_true.inverse() * T_Aa_Ab_estimate;
  MergeError e;
  e.trans_err_m = E.translation().norm();
  e.rot_err_deg = Eigen::AngleAxisd(E.rotation()).angle() * 180.0 / M_PI;
  e.wrong = e.trans_err_m > kWrongMergeTranslationM || e.rot_err_deg > kWrongMergeRotationDeg;
  return e;
}

}  // namespace muitare::server
