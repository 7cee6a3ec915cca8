#include "server/registration/icp.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>

#include "server/registration/cloud_file.hpp"
#include "server/registration/voxel_downsample.hpp"
#include "tests/server/merge/synthetic_world.hpp"

namespace muitare::server::registration {
namespace {

double rot_err_deg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180.0 / std::numbers::pi;
}

// A structured scene (room, clutter, floor) scanned by the synthetic 16-channel lidar.
std::vector<Eigen::Vector3f> scene(const Eigen::Isometry3d& T_W_S, uint32_t seed) {
  test::World w;
  w.add_room(-15, -12, 15, 12);
  w.add_clutter(-14, -11, 14, 11, 30, 7, 0.0);
  std::mt19937 rng(seed);
  test::Lidar lidar;
  lidar.noise_m = 0.02;
  return test::scan(w, T_W_S, lidar, rng);
}

TEST(Icp, RecoversAKnownTransformWithNoiseAndOutliers) {
  const Eigen::Isometry3d T_W_target = test::planar(0, 0, 0, 0.5);
  const Eigen::Isometry3d T_W_source = test::planar(0.6, -0.4, 0.12, 0.5);
  auto target = scene(T_W_target, 1);
  auto source = scene(T_W_source, 2);
  // 10% outliers scattered through the volume.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-15, 15);
  const size_t n = source.size() / 10;
  for (size_t i = 0; i < n; ++i) source.emplace_back(u(rng), u(rng), u(rng) / 5);
  IcpConfig cfg;
  const auto r = align_coarse_to_fine(source, target, Eigen::Isometry3d::Identity(), {{0.5, 2.0}, {0.2, 0.6}}, cfg);
  const Eigen::Isometry3d truth = T_W_target.inverse() * T_W_source;
  ASSERT_TRUE(r.converged);
  EXPECT_LT((r.T_target_source.translation() - truth.translation()).norm(), 0.05);
  EXPECT_LT(rot_err_deg(r.T_target_source, truth), 0.3);
  EXPECT_GT(r.inlier_ratio, 0.6);
  EXPECT_LT(r.fitness, 0.15);
  EXPECT_GT(r.information.trace(), 0.0);
}

TEST(Icp, FailsCleanlyOnBadInput) {
  IcpConfig cfg;
  const std::vector<Eigen::Vector3f> none;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Eigen::Vector3f> nans(100, Eigen::Vector3f(nan, nan, nan));
  const std::vector<Eigen::Vector3f> one = {{1, 2, 3}};
  EXPECT_FALSE(align_point_to_plane(none, none, Eigen::Isometry3d::Identity(), cfg).converged);
  EXPECT_FALSE(align_point_to_plane(nans, nans, Eigen::Isometry3d::Identity(), cfg).converged);
  EXPECT_FALSE(align_point_to_plane(one, one, Eigen::Isometry3d::Identity(), cfg).converged);
  const auto cloud = scene(test::planar(0, 0, 0, 0.5), 1);
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(align_point_to_plane(cloud, cloud, bad, cfg).converged);
  // Far apart clouds: no correspondences.
  std::vector<Eigen::Vector3f> far = cloud;
  for (auto& p : far) p.x() += 1000;
  EXPECT_FALSE(align_point_to_plane(far, cloud, Eigen::Isometry3d::Identity(), cfg).converged);
}

TEST(VoxelDownsample, OneCentroidPerVoxel) {
  const std::vector<Eigen::Vector3f> pts = {{0.1f, 0.1f, 0.1f}, {0.3f, 0.3f, 0.3f}, {1.5f, 0, 0},
                                            {std::numeric_limits<float>::quiet_NaN(), 0, 0}, {1e30f, 0, 0}};
  const auto d = voxel_downsample(pts, 1.0);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_NEAR(d[0].x(), 0.2f, 1e-6);
  EXPECT_EQ(voxel_downsample(pts, 0.0).size(), 4u);  // no voxel: only the non-finite one goes
}

// The real scan pair (small_gicp's data): register from the identity, compare to the reference.
TEST(Icp, RealLidarPairFromIdentity) {
  // MUITARE_REFERENCE_DATA, else the CMake default beside the checkout (MUITARE_SOURCE_DIR/../shared/data):
  // the ctest ENVIRONMENT list in cmake/muitare.cmake currently passes only its first variable.
  std::filesystem::path root;
  if (const char* r = std::getenv("MUITARE_REFERENCE_DATA")) {
    root = r;
  } else if (const char* src = std::getenv("MUITARE_SOURCE_DIR")) {
    root = std::filesystem::path(src) / ".." / "shared" / "data";
  } else {
    GTEST_SKIP() << "neither MUITARE_REFERENCE_DATA nor MUITARE_SOURCE_DIR is set: real-pair registration not checked";
  }
  const std::filesystem::path dir = root / "lidar-pair";
  if (!std::filesystem::exists(dir / "source.ply")) GTEST_SKIP() << "no " << dir << "/source.ply: real pair absent";
  const auto src = read_cloud_file((dir / "source.ply").string());
  const auto tgt = read_cloud_file((dir / "target.ply").string());
  ASSERT_TRUE(src.ok()) << src.error;
  ASSERT_TRUE(tgt.ok()) << tgt.error;
  EXPECT_GT(src.points.size(), 50000u);
  Eigen::Matrix4d ref;
  std::ifstream f(dir / "T_target_source.txt");
  for (int i = 0; i < 16; ++i) f >> ref(i / 4, i % 4);
  ASSERT_TRUE(f) << "cannot read T_target_source.txt";
  const Eigen::Isometry3d T_ref(ref);
  IcpConfig cfg;
  const auto r = align_coarse_to_fine(src.points, tgt.points, Eigen::Isometry3d::Identity(),
                                      coarse_to_fine_stages(0.1), cfg);
  ASSERT_TRUE(r.converged);
  const double t_err = (r.T_target_source.translation() - T_ref.translation()).norm();
  const double r_err = rot_err_deg(r.T_target_source, T_ref);
  RecordProperty("translation_error_m", std::to_string(t_err));
  RecordProperty("rotation_error_deg", std::to_string(r_err));
  EXPECT_LT(t_err, 0.05);
  EXPECT_LT(r_err, 0.3);
}

}  // namespace
}  // namespace muitare::server::registration
