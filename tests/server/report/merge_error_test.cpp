#include <gtest/gtest.h>

#include <cmath>

#include "server/report/merge_error.hpp"

namespace muitare::server {
namespace {

Eigen::Isometry3d pose(double x, double y, double yaw_deg) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, 0);
  T.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

MergeRecord record(int a, int b) {
  MergeRecord r;
  r.agents = {a, b};
  r.time_s = 12;
  return r;
}

TEST(MergeError, MeasuresTheResidualTransform) {
  const MergeError e = merge_error(pose(1, 2, 10), pose(1.3, 2.4, 12));
  EXPECT_NEAR(e.rot_err_deg, 2.0, 1e-9);
  EXPECT_FALSE(e.wrong);
  EXPECT_TRUE(merge_error(pose(0, 0, 0), pose(1.6, 0, 0)).wrong);  // beyond 1.5 m
  EXPECT_TRUE(merge_error(pose(0, 0, 0), pose(0, 0, 6)).wrong);    // beyond 5 degrees
}

TEST(AddMerge, FillsErrorsAndCountsWrongMergesOnlyWithTruth) {
  RunReport rep;
  add_merge(rep, record(1, 2), pose(0.1, 0, 0), pose(0, 0, 0));
  add_merge(rep, record(2, 3), pose(30, 0, 180), pose(0, 0, 0));
  add_merge(rep, record(1, 3), pose(5, 5, 0), std::nullopt);
  ASSERT_EQ(rep.merges.size(), 3u);
  EXPECT_NEAR(*rep.merges[0].trans_err_m, 0.1, 1e-9);
  EXPECT_FALSE(rep.merges[0].wrong);
  EXPECT_TRUE(rep.merges[1].wrong);
  EXPECT_FALSE(rep.merges[2].trans_err_m.has_value());  // no truth: unknown, not "right"
  EXPECT_FALSE(rep.merges[2].rot_err_deg.has_value());
  EXPECT_EQ(rep.wrong_merges, 1);
}

}  // namespace
}  // namespace muitare::server
