// Free-space consistency (free_space_check.hpp) and the transform plausibility figures
// (transform_checks.hpp) on constructed cases: a hall with a periodic pillar grid seen by two agents, the
// true transform against the transform shifted by one grid period (the garage's translation alias), and
// hostile input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "server/merge/free_space_check.hpp"
#include "server/merge/merge_config.hpp"
#include "server/registration/icp.hpp"
#include "server/merge/sequence_matching.hpp"
#include "server/merge/transform_checks.hpp"
#include "tests/server/merge/synthetic_world.hpp"

namespace muitare::server::merge {
namespace {

using test::planar;

// A 60 x 20 m hall with pillars every 8 m and its four walls: shifting by 8 m maps pillars onto pillars
// (locally an alias) but not the walls.
test::World pillar_hall() {
  test::World w;
  w.add_room(0, 0, 60, 20);
  for (double x = 6; x < 58; x += 8) {
    for (double y = 6; y <= 14; y += 8) w.add(x - 0.3, y - 0.3, x + 0.3, y + 0.3, 3.0);
  }
  return w;
}

struct Scans {
  std::vector<Eigen::Isometry3d> T_A_S;
  std::vector<std::vector<Eigen::Vector3f>> points;
  std::vector<ScanRef> refs() const {
    std::vector<ScanRef> out;
    for (size_t i = 0; i < T_A_S.size(); ++i) out.push_back(ScanRef{&T_A_S[i], &points[i]});
    return out;
  }
};

// An agent with odometry origin T_W_A scanning at the given world positions (sensor 0.5 m up).
Scans scan_route(const test::World& w, const Eigen::Isometry3d& T_W_A, const std::vector<Eigen::Vector2d>& route,
                 uint32_t seed) {
  std::mt19937 rng(seed);
  test::Lidar lidar;
  lidar.azimuth_steps = 450;
  Scans s;
  for (const auto& p : route) {
    const Eigen::Isometry3d T_W_S = planar(p.x(), p.y(), 0.3, 0.5);
    s.T_A_S.push_back(T_W_A.inverse() * T_W_S);
    s.points.push_back(test::scan(w, T_W_S, lidar, rng));
  }
  return s;
}

TEST(FreeSpaceCheck, TheTrueTransformPutsWallsOnWallsAndTheShiftedOneIntoFreeSpace) {
  const auto hall = pillar_hall();
  const Eigen::Isometry3d T_W_Aa = planar(3, 2, 0.4), T_W_Ab = planar(40, 15, -2.0);
  const Scans a = scan_route(hall, T_W_Aa, {{10, 10}, {14, 9}, {18, 10}, {22, 11}}, 1);
  const Scans b = scan_route(hall, T_W_Ab, {{26, 10}, {22, 10}, {18, 9}, {14, 10}}, 2);
  const Eigen::Isometry3d T_true = T_W_Aa.inverse() * T_W_Ab;
  const FreeSpaceConfig cfg;
  const auto ok = check_free_space_both(a.refs(), b.refs(), T_true, cfg);
  EXPECT_GT(ok.observed, 500);
  EXPECT_LT(ok.violation_share(), 0.05);
  // One pillar period off across the hall: half the pillars land on pillars, the long walls in the open.
  const Eigen::Isometry3d T_alias = T_W_Aa.inverse() * planar(0, 8, 0) * T_W_Ab;
  const auto bad = check_free_space_both(a.refs(), b.refs(), T_alias, cfg);
  EXPECT_GT(bad.observed, 500);
  EXPECT_GT(bad.violation_share(), 0.10) << bad.violations << " of " << bad.observed;
  // A small error of T (0.2 m, 1 degree) is not a contradiction.
  const Eigen::Isometry3d T_near = T_W_Aa.inverse() * planar(0.2, -0.1, 0.0175) * T_W_Ab;
  EXPECT_LT(check_free_space_both(a.refs(), b.refs(), T_near, cfg).violation_share(), 0.10);
}

TEST(FreeSpaceCheck, ScansThatNeverSawTheSamePlaceSayNothing) {
  const auto hall = pillar_hall();
  const Scans a = scan_route(hall, Eigen::Isometry3d::Identity(), {{10, 10}}, 1);
  const Scans b = scan_route(hall, Eigen::Isometry3d::Identity(), {{50, 10}}, 2);
  // b placed 500 m away: nothing of a's is near.
  const auto r = check_free_space_both(a.refs(), b.refs(), planar(500, 0, 0), FreeSpaceConfig{});
  EXPECT_EQ(r.observed, 0);
  EXPECT_EQ(r.violation_share(), 0.0);
}

TEST(FreeSpaceCheck, HostileInputIsCountedAsNothing) {
  const auto hall = pillar_hall();
  Scans a = scan_route(hall, Eigen::Isometry3d::Identity(), {{10, 10}}, 1);
  const FreeSpaceConfig cfg;
  EXPECT_EQ(check_free_space_both({}, {}, Eigen::Isometry3d::Identity(), cfg).observed, 0);
  EXPECT_EQ(check_free_space_both(a.refs(), {}, Eigen::Isometry3d::Identity(), cfg).observed, 0);
  Eigen::Isometry3d nan = Eigen::Isometry3d::Identity();
  nan.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(check_free_space_both(a.refs(), a.refs(), nan, cfg).observed, 0);
  // Non-finite and absurdly far points, null references: skipped, no crash.
  a.points[0].push_back(Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  a.points[0].push_back(Eigen::Vector3f(1e9f, 0, 0));
  std::vector<ScanRef> refs = a.refs();
  refs.push_back(ScanRef{nullptr, nullptr});
  const auto self = check_free_space_both(refs, refs, Eigen::Isometry3d::Identity(), cfg);
  EXPECT_GT(self.observed, 100);
  EXPECT_LT(self.violation_share(), 0.02);
  FreeSpaceConfig zero = cfg;
  zero.voxel_m = 0;
  EXPECT_EQ(check_free_space_both(a.refs(), a.refs(), Eigen::Isometry3d::Identity(), zero).observed, 0);
}

TEST(TransformChecks, TiltObservabilityAndHeightSpread) {
  EXPECT_NEAR(tilt_rad(planar(3, 4, 2.0, 1.0)), 0.0, 1e-9);
  Eigen::Isometry3d tilted = Eigen::Isometry3d::Identity();
  tilted.linear() = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_NEAR(tilt_rad(tilted), 0.1, 1e-9);

  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  EXPECT_EQ(horizontal_observability(H), 0.0);
  H(3, 3) = 100;  // walls across x only: y is free (a strip between two walls)
  H(5, 5) = 50;
  EXPECT_EQ(horizontal_observability(H), 0.0);
  H(4, 4) = 25;
  EXPECT_NEAR(horizontal_observability(H), 0.25, 1e-12);
  H(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(horizontal_observability(H), 0.0);

  EXPECT_EQ(height_spread_m({}), 0.0);
  EXPECT_NEAR(height_spread_m({planar(0, 0, 0, 0.1), planar(5, 0, 0, 0.0), planar(9, 0, 0, 3.3)}), 3.2, 1e-9);
}

// The figure behind MergeConfig::min_horizontal_observability: ICP between two scans of a straight
// corridor (two parallel walls, no end in range) leaves the direction along it free; in a room with
// clutter every horizontal direction is held. The gate (0.3) lies between the two.
TEST(TransformChecks, ObservabilityOfACorridorAlignmentIsBelowTheGateAndOfARoomAbove) {
  test::Lidar lidar;
  lidar.azimuth_steps = 360;
  std::mt19937 rng(7);
  auto observability = [&](const test::World& w, const Eigen::Isometry3d& T_W_target, const Eigen::Isometry3d& T_W_source) {
    const auto target = test::scan(w, T_W_target, lidar, rng);
    const auto source = test::scan(w, T_W_source, lidar, rng);
    registration::IcpConfig icp;
    const auto r = registration::align_point_to_plane(source, target, T_W_target.inverse() * T_W_source, icp);
    EXPECT_TRUE(r.converged);
    return horizontal_observability(r.information);
  };
  test::World corridor;
  corridor.add(-200, -2.2, 200, -2.0, 3.0);
  corridor.add(-200, 2.0, 200, 2.2, 3.0);
  const double o_corridor = observability(corridor, planar(0, 0, 0, 0.5), planar(1.0, 0.3, 0.05, 0.5));
  test::World room;
  room.add_room(0, 0, 20, 15);
  room.add_clutter(0.5, 0.5, 19.5, 14.5, 25, 3, {Eigen::Vector4d(2, 5, 18, 9)});
  const double o_room = observability(room, planar(5, 7, 0, 0.5), planar(6.0, 7.3, 0.05, 0.5));
  const MergeConfig cfg;
  EXPECT_LT(o_corridor, cfg.min_horizontal_observability) << o_corridor;
  EXPECT_GT(o_room, cfg.min_horizontal_observability) << o_room;
}

// The sequence-level height rule: a sequence whose pairs agree in the plane but one of which implies a
// transform one garage floor (3.2 m) higher (a ramp on one side, a flat floor on the other) is invalid.
TEST(IsMatchValid, APairOneFloorOffInHeightInvalidatesTheSequence) {
  std::vector<Eigen::Isometry3d> same_floor, one_off;
  for (int k = 0; k < 5; ++k) {
    same_floor.push_back(planar(10.0 + 0.1 * k, 5.0, 0.5, 0.05 * (k % 2)));
    one_off.push_back(planar(10.0 + 0.1 * k, 5.0, 0.5, k == 4 ? 3.2 : 0.0));
  }
  EXPECT_TRUE(is_match_valid(same_floor, 8, 8, 2.0, 0.2, 0.5));
  EXPECT_FALSE(is_match_valid(one_off, 8, 8, 2.0, 0.2, 0.5));
  EXPECT_TRUE(is_match_valid(one_off, 8, 8, 2.0, 0.2));  // without the height rule it passed (planar check)
}

}  // namespace
}  // namespace muitare::server::merge
