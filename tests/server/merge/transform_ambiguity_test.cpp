// The ambiguity test of a candidate transform (transform_ambiguity.hpp) on constructed cases: a block of
// six identical square rooms (as the simulator's rooms world: the same walls, doors at other places), two
// agents seeing the same room (the truth: the doors line up only under the true T) and two agents in
// different rooms with T mapping one room onto the other turned by a quarter turn (the alias every local
// gate accepts: walls on walls, only the doors disagree, and they disagree as much under its turned
// competitors). Hostile input says nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "server/merge/overlap_cloud.hpp"
#include "server/merge/transform_ambiguity.hpp"
#include "tests/server/merge/synthetic_world.hpp"

namespace muitare::server::merge {
namespace {

using test::planar;

// 3 x 2 rooms of 10 m x 10 m (walls 0.2 m thick, 3 m high), doors 1.8 m wide at fixed irregular places.
test::World room_block() {
  test::World w;
  const double t = 0.1, h = 3.0, door = 1.8;
  // A wall along x at y = at from x0 to x1 with a door centred at d (none when d < 0).
  auto wall_x = [&](double at, double x0, double x1, double d) {
    if (d < 0) return w.add(x0, at - t, x1, at + t, h);
    w.add(x0, at - t, d - door / 2, at + t, h);
    w.add(d + door / 2, at - t, x1, at + t, h);
  };
  auto wall_y = [&](double at, double y0, double y1, double d) {
    if (d < 0) return w.add(at - t, y0, at + t, y1, h);
    w.add(at - t, y0, at + t, d - door / 2, h);
    w.add(at - t, d + door / 2, at + t, y1, h);
  };
  wall_x(0, -t, 30 + t, -1);
  wall_x(20, -t, 30 + t, -1);
  wall_y(0, 0, 20, -1);
  wall_y(30, 0, 20, -1);
  wall_x(10, 0, 10, 3.1);
  wall_x(10, 10, 20, 17.6);
  wall_x(10, 20, 30, 24.2);
  wall_y(10, 0, 10, 6.8);
  wall_y(10, 10, 20, 13.0);
  wall_y(20, 0, 10, 2.7);
  wall_y(20, 10, 20, 15.9);
  // One crate per room, each at another place in its room (the simulator's rooms have one too).
  const double crates[6][2] = {{2.2, 7.4}, {16.1, 2.5}, {27.3, 6.0}, {4.4, 12.1}, {12.6, 16.8}, {23.0, 13.3}};
  for (const auto& c : crates) w.add(c[0] - 0.4, c[1] - 0.4, c[0] + 0.4, c[1] + 0.4, 0.8);
  return w;
}

struct Agent {
  Eigen::Isometry3d T_W_A;
  std::vector<Eigen::Isometry3d> T_A_S;
  std::vector<std::vector<Eigen::Vector3f>> points;
  std::vector<ScanRef> refs() const {
    std::vector<ScanRef> out;
    for (size_t i = 0; i < T_A_S.size(); ++i) out.push_back(ScanRef{&T_A_S[i], &points[i]});
    return out;
  }
  std::vector<Eigen::Vector3f> cloud_A() const {
    std::vector<Eigen::Vector3f> out;
    for (size_t i = 0; i < T_A_S.size(); ++i) append_points_in_frame(T_A_S[i], points[i], 25.0, out);
    return out;
  }
  Eigen::Vector3d centre_A() const {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& T : T_A_S) c += T.translation();
    return c / static_cast<double>(T_A_S.size());
  }
};

// Scans at the world positions (sensor 0.5 m up, heading yaw).
Agent scan_at(const test::World& w, const Eigen::Isometry3d& T_W_A, const std::vector<Eigen::Vector3d>& xy_yaw, uint32_t seed) {
  std::mt19937 rng(seed);
  test::Lidar lidar;
  lidar.azimuth_steps = 450;
  Agent a;
  a.T_W_A = T_W_A;
  for (const auto& p : xy_yaw) {
    const Eigen::Isometry3d T_W_S = planar(p.x(), p.y(), p.z(), 0.5);
    a.T_A_S.push_back(T_W_A.inverse() * T_W_S);
    a.points.push_back(test::scan(w, T_W_S, lidar, rng));
  }
  return a;
}

AmbiguityResult judge(const Agent& a, const Agent& b, const Eigen::Isometry3d& T_Aa_Ab) {
  const registration::IcpConfig icp;
  const std::vector<registration::IcpStage> stages = {{0.6, 3.0}, {0.3, 1.0}};
  return judge_ambiguity(b.cloud_A(), a.cloud_A(), a.refs(), b.refs(), T_Aa_Ab, b.centre_A(), AmbiguityConfig{},
                         FreeSpaceConfig{}, stages, icp);
}

// Room (0..10, 0..10) seen by agent a; the places b scans (in its room, relative to the room's corner).
const std::vector<Eigen::Vector3d> kRoute = {{3, 3, 0.2}, {6.5, 3.5, 1.0}, {7, 6.5, 2.0}, {3.5, 7, 3.0}, {5, 5, 4.0}};

std::vector<Eigen::Vector3d> shifted(const std::vector<Eigen::Vector3d>& route, double dx, double dy) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : route) out.push_back({p.x() + dx, p.y() + dy, p.z()});
  return out;
}

TEST(TransformAmbiguity, TheTrueTransformInARoomOfTheBlockIsUnambiguous) {
  const auto world = room_block();
  const Agent a = scan_at(world, planar(2, 1, 0.3), kRoute, 1);
  const Agent b = scan_at(world, planar(8, 9, -2.1), shifted(kRoute, 0.4, -0.3), 2);
  const Eigen::Isometry3d T_true = a.T_W_A.inverse() * b.T_W_A;
  const AmbiguityResult r = judge(a, b, T_true);
  ASSERT_TRUE(r.judged);
  EXPECT_FALSE(r.ambiguous) << "own " << r.own.violation_share() << " best competitor " << r.best_competitor_share;
  EXPECT_LT(r.own.violation_share(), 0.02);
  ASSERT_EQ(r.competitors.size(), 3u);
}

TEST(TransformAmbiguity, AQuarterTurnedIdenticalRoomElsewhereIsAmbiguous) {
  const auto world = room_block();
  const Agent a = scan_at(world, planar(2, 1, 0.3), kRoute, 1);
  // b scans the room at (10..20, 10..20); the alias maps that room onto a's, turned by a quarter turn
  // about its centre: the walls coincide, the doors do not.
  const Agent b = scan_at(world, planar(18, 12, 2.4), shifted(kRoute, 10.4, 9.7), 2);
  const Eigen::Isometry3d M = Eigen::Translation3d(5, 5, 0) * Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()) *
                              Eigen::Translation3d(-15, -15, 0);
  const Eigen::Isometry3d T_alias = a.T_W_A.inverse() * Eigen::Isometry3d(M) * b.T_W_A;
  const AmbiguityResult r = judge(a, b, T_alias);
  ASSERT_TRUE(r.judged);
  EXPECT_TRUE(r.ambiguous) << "own " << r.own.violation_share() << " best competitor " << r.best_competitor_share;
  // ... and a local free-space gate alone (max_free_space_violation_share 0.15) would have let it pass.
  EXPECT_LT(r.own.violation_share(), 0.15);
}

TEST(TransformAmbiguity, HostileOrEmptyInputIsNotJudged) {
  const auto world = room_block();
  const Agent a = scan_at(world, planar(2, 1, 0.3), kRoute, 1);
  const registration::IcpConfig icp;
  const std::vector<registration::IcpStage> stages = {{0.6, 3.0}, {0.3, 1.0}};
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  const auto cloud = a.cloud_A();
  EXPECT_FALSE(judge_ambiguity({}, cloud, a.refs(), a.refs(), I, a.centre_A(), {}, {}, stages, icp).judged);
  EXPECT_FALSE(judge_ambiguity(cloud, {}, a.refs(), a.refs(), I, a.centre_A(), {}, {}, stages, icp).judged);
  Eigen::Isometry3d nan = I;
  nan.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(judge_ambiguity(cloud, cloud, a.refs(), a.refs(), nan, a.centre_A(), {}, {}, stages, icp).judged);
  EXPECT_FALSE(judge_ambiguity(cloud, cloud, a.refs(), a.refs(), I, Eigen::Vector3d::Constant(NAN), {}, {}, stages, icp).judged);
  // Nothing of the other side observed (500 m away): no verdict, so never a hold.
  const AmbiguityResult far = judge_ambiguity(cloud, cloud, a.refs(), a.refs(), planar(500, 0, 0), a.centre_A(), {}, {}, stages, icp);
  EXPECT_FALSE(far.judged);
  EXPECT_FALSE(far.ambiguous);
  AmbiguityConfig off;
  off.enabled = false;
  EXPECT_FALSE(judge_ambiguity(cloud, cloud, a.refs(), a.refs(), I, a.centre_A(), off, {}, stages, icp).judged);
  AmbiguityConfig one_turn;
  one_turn.turns = 1;  // no competitor can be formed
  EXPECT_FALSE(judge_ambiguity(cloud, cloud, a.refs(), a.refs(), I, a.centre_A(), one_turn, {}, stages, icp).ambiguous);
}

}  // namespace
}  // namespace muitare::server::merge
