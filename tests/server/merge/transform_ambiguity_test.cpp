// The ambiguity test of a candidate transform (transform_ambiguity.hpp) on constructed cases: a block of
// six identical square rooms (as the simulator's rooms world: the same walls, doors at other places), two
// agents seeing the same room (the truth: the doors line up only under the true T) and two agents in
// different rooms with T mapping one room onto the other turned by a quarter turn (the alias every local
// gate accepts: walls on walls, only the doors disagree, and they disagree as much under its turned
// competitors). Session 10: the room next door (shifted, not turned) against a place competitor, T
// judged at its own best fit, the grouping of alternative matches. Hostile input says nothing.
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
  // The scans [first, last) as one cloud in A (all of them by default).
  std::vector<Eigen::Vector3f> cloud_A(size_t first = 0, size_t last = std::numeric_limits<size_t>::max()) const {
    std::vector<Eigen::Vector3f> out;
    for (size_t i = first; i < std::min(last, T_A_S.size()); ++i) append_points_in_frame(T_A_S[i], points[i], 25.0, out);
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

// The same with T's overlap in a's scans [a_first, a_last) and place competitors.
AmbiguityResult judge_with_places(const Agent& a, size_t a_first, size_t a_last, const Agent& b, const Eigen::Isometry3d& T_Aa_Ab,
                                  const std::vector<CompetitorStart>& places, AmbiguityConfig config = {}) {
  const registration::IcpConfig icp;
  const std::vector<registration::IcpStage> stages = {{0.6, 3.0}, {0.3, 1.0}};
  return judge_ambiguity(b.cloud_A(), a.cloud_A(a_first, a_last), a.refs(), b.refs(), T_Aa_Ab, b.centre_A(), config,
                         FreeSpaceConfig{}, stages, icp, nullptr, places);
}

// A place competitor as the engine forms it: started from one alternative match's transform (a metre and
// a few degrees off), over b's cloud and a's scans [a_first, a_last) at that place.
CompetitorStart place_start(const Agent& a, size_t a_first, size_t a_last, const Agent& b, const Eigen::Isometry3d& T_Aa_Ab) {
  CompetitorStart start;
  start.T_Aa_Ab = T_Aa_Ab * planar(0.5, -0.4, 0.05);
  start.source_Ab = b.cloud_A();
  start.target_Aa = a.cloud_A(a_first, a_last);
  start.votes = 3;
  return start;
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

// The room next door, as in the simulator's runs: the overlap spans two rooms on each side. a scans the
// rooms (0..10, 0..10), (10..20, 0..10) and (20..30, 0..10) (scans 0-4, 5-9, 10-14); b scans the second
// and the third. The alias puts b's two rooms onto a's first two: shifted 10 m, not turned.
struct NextDoor {
  test::World world = room_block();
  Agent a = scan_at(world, planar(2, 1, 0.3), concat({kRoute, shifted(kRoute, 10.0, 0.0), shifted(kRoute, 20.0, 0.0)}), 1);
  Agent b = scan_at(world, planar(18, 2, 2.4), concat({shifted(kRoute, 10.4, -0.3), shifted(kRoute, 20.4, -0.3)}), 2);
  Eigen::Isometry3d T_true = a.T_W_A.inverse() * b.T_W_A;
  Eigen::Isometry3d T_alias = a.T_W_A.inverse() * Eigen::Isometry3d(Eigen::Translation3d(-10, 0, 0)) * b.T_W_A;
  static std::vector<Eigen::Vector3d> concat(const std::vector<std::vector<Eigen::Vector3d>>& parts) {
    std::vector<Eigen::Vector3d> out;
    for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
    return out;
  }
};

TEST(TransformAmbiguity, TheRoomNextDoorIsAmbiguousOnceTheTruePlaceCompetes) {
  const NextDoor s;
  // The place competitor alone (no turns: in this clean block the two-room strip also fits its half turn,
  // which the simulator's runs did not, inliers 0.16-0.53 there): no competitor, no verdict against T.
  AmbiguityConfig places_only;
  places_only.turns = 1;
  const AmbiguityResult without = judge_with_places(s.a, 0, 10, s.b, s.T_alias, {}, places_only);
  EXPECT_FALSE(without.ambiguous);
  // With the place that b's keyframes also look like (a's scans of the true rooms) as a competitor.
  const AmbiguityResult r = judge_with_places(s.a, 0, 10, s.b, s.T_alias, {place_start(s.a, 5, 15, s.b, s.T_true)}, places_only);
  ASSERT_TRUE(r.judged);
  EXPECT_TRUE(r.ambiguous) << "own " << r.own.violation_share() << " best " << r.best_competitor_share;
  ASSERT_EQ(r.competitors.size(), 1u);
  const AmbiguityCompetitor& place = r.competitors.back();
  EXPECT_EQ(place.kind, AmbiguityCompetitor::Kind::kPlace);
  EXPECT_EQ(place.votes, 3);
  ASSERT_TRUE(place.fits);
  // Its ICP found the true transform from the single match's rough one.
  const Eigen::Isometry3d e = s.T_true.inverse() * place.T_Aa_Ab;
  EXPECT_LT(e.translation().norm(), 0.2);
  EXPECT_LT(place.free_space.violation_share(), r.own.violation_share());
}

TEST(TransformAmbiguity, TheTrueRoomStaysUnambiguousAgainstTheRoomNextDoor) {
  const NextDoor s;
  const AmbiguityResult r = judge_with_places(s.a, 5, 15, s.b, s.T_true, {place_start(s.a, 0, 10, s.b, s.T_alias)});
  ASSERT_TRUE(r.judged);
  EXPECT_FALSE(r.ambiguous) << "own " << r.own.violation_share() << " best " << r.best_competitor_share;
  ASSERT_EQ(r.competitors.size(), 4u);
  const AmbiguityCompetitor& place = r.competitors.back();
  ASSERT_TRUE(place.fits) << "the room next door fits as well as walls go (inliers " << place.inlier_ratio << ")";
  EXPECT_GT(place.free_space.violation_share(), 2.0 * r.own.violation_share());
}

TEST(TransformAmbiguity, TIsJudgedAtItsOwnBestFitLikeItsCompetitors) {
  const NextDoor s;
  // The detection's T of a true overlap, 0.4 m and 3 degrees off: its competitors are re-aligned by ICP,
  // so T must be too, or an aligned alias looks as plausible as a misaligned truth.
  const Eigen::Isometry3d T_rough = s.T_true * planar(0.3, 0.25, 0.05);
  const std::vector<CompetitorStart> places = {place_start(s.a, 0, 10, s.b, s.T_alias)};
  const AmbiguityResult r = judge_with_places(s.a, 5, 15, s.b, T_rough, places);
  ASSERT_TRUE(r.judged);
  EXPECT_FALSE(r.ambiguous) << "own " << r.own.violation_share() << " best " << r.best_competitor_share;
  EXPECT_LT((s.T_true.inverse() * r.own_T_Aa_Ab).translation().norm(), 0.2);
  AmbiguityConfig as_given;
  as_given.realign_own = false;
  const AmbiguityResult rough = judge_with_places(s.a, 5, 15, s.b, T_rough, places, as_given);
  ASSERT_TRUE(rough.judged);
  EXPECT_GT(rough.own.violation_share(), r.own.violation_share());
  EXPECT_TRUE(rough.ambiguous) << "as given " << rough.own.violation_share() << " best " << rough.best_competitor_share;
  EXPECT_TRUE(rough.own_T_Aa_Ab.isApprox(T_rough));
}

TEST(TransformAmbiguity, PlaceAlternativesAreGroupedByTheTransformTheyImply) {
  AmbiguityConfig config;
  const Eigen::Isometry3d T = planar(1, 2, 0.3);
  const Eigen::Isometry3d next_door = T * planar(10, 0, 0);
  const Eigen::Isometry3d turned = T * planar(3, 12, std::numbers::pi / 2);
  Eigen::Isometry3d nan = next_door;
  nan.translation().y() = std::numeric_limits<double>::quiet_NaN();
  const std::vector<PlaceAlternative> alternatives = {
      {turned, 0.30},                           // one vote, but the best distance of all
      {next_door, 0.35},                        //
      {next_door * planar(0.8, -0.5, 0.1), 0.33},  // agrees with next_door (2 m / 0.2 rad)
      {next_door * planar(-0.6, 0.9, -0.05), 0.40},
      {T * planar(0.3, 0.2, 0.05), 0.20},       // T itself: not a competitor
      {T * planar(0, 25, 0), 0.50},             // no plausible match (above place_max_distance)
      {nan, 0.10},                              // not finite: ignored
      {T * planar(-14, 3, std::numbers::pi), std::numeric_limits<double>::quiet_NaN()},
  };
  const auto groups = group_place_alternatives(alternatives, T, config);
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].votes, 3);  // most votes first
  EXPECT_NEAR(groups[0].best_distance, 0.33, 1e-12);
  EXPECT_TRUE(groups[0].T_Aa_Ab.isApprox(next_door * planar(0.8, -0.5, 0.1)));  // its best member's transform
  EXPECT_EQ(groups[1].votes, 1);
  EXPECT_TRUE(groups[1].T_Aa_Ab.isApprox(turned));
  config.max_place_competitors = 1;
  EXPECT_EQ(group_place_alternatives(alternatives, T, config).size(), 1u);
  config.max_place_competitors = 0;
  EXPECT_TRUE(group_place_alternatives(alternatives, T, config).empty());
  EXPECT_TRUE(group_place_alternatives({}, T, AmbiguityConfig{}).empty());
  Eigen::Isometry3d bad_T = T;
  bad_T.translation().x() = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(group_place_alternatives(alternatives, bad_T, AmbiguityConfig{}).empty());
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
  // Place competitors with nothing to align or a non-finite start: judged as not fitting, never a hold.
  CompetitorStart empty;
  CompetitorStart nan_start;
  nan_start.T_Aa_Ab = nan;
  nan_start.source_Ab = cloud;
  nan_start.target_Aa = cloud;
  const AmbiguityResult hostile_places =
      judge_ambiguity(cloud, cloud, a.refs(), a.refs(), I, a.centre_A(), one_turn, {}, stages, icp, nullptr, {empty, nan_start});
  EXPECT_TRUE(hostile_places.judged);
  EXPECT_FALSE(hostile_places.ambiguous);
  ASSERT_EQ(hostile_places.competitors.size(), 2u);
  EXPECT_FALSE(hostile_places.competitors[0].fits);
  EXPECT_FALSE(hostile_places.competitors[1].fits);
}

}  // namespace
}  // namespace muitare::server::merge
