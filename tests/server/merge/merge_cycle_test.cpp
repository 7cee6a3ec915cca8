// Three agents whose pairwise connections disagree around the cycle: agents 1-2 and 1-3 truly overlap in a
// cluttered garage, agents 2-3 "overlap" in two identical rooms 100 m apart (aliasing). The two true edges
// form the sub-map; the third closes a cycle that disagrees by 100 m and must not be merged. smmr is used
// so that every detected connection reaches the graph at once: the cycle check alone has to stop it.
#include <gtest/gtest.h>

#include <numbers>

#include "server/merge/merge_engine.hpp"
#include "tests/server/merge/scenario.hpp"

namespace muitare::server::merge {
namespace {

// Drives `a` from `start_W` (a jump: the test teleports the agent, its odometry stays exact) along `route`.
void drive_from(MergeEngine& engine, test::ScriptedAgent& a, const Eigen::Vector2d& start_W, double yaw_W,
                std::vector<Eigen::Vector2d> route, const test::World& world, std::mt19937& rng, double* t) {
  test::Lidar lidar;
  a.pos_W = start_W;
  a.yaw_W = yaw_W;
  a.route_W = std::move(route);
  a.route_next = 0;
  a.since_keyframe = 1e9;
  while (a.route_next < a.route_W.size()) {
    a.step(0.5, nullptr);
    *t += 0.5;
    if (a.keyframe_due()) {
      ASSERT_EQ(engine.add_keyframe(a.make_keyframe(world, lidar, *t, rng)), KeyframeVerdict::kAccepted);
    }
  }
}

test::World garage_and_two_identical_rooms() {
  test::World w = test::overlap_scenario().world;  // the cluttered 40 x 30 m garage at the origin
  for (auto b : test::aliased_scenario().world.boxes) {  // identical rooms at y = 0 and 100, moved by 100 m
    b.lo.y() += 100;
    b.hi.y() += 100;
    w.boxes.push_back(b);
  }
  return w;
}

double translation_error(const Eigen::Isometry3d& estimate, const Eigen::Isometry3d& truth) {
  return (truth.inverse() * estimate).translation().norm();
}

TEST(MergeEngineCycle, ThreeAgentsWhoseTransformsDisagreeAroundTheCycleAreNotMerged) {
  const test::World world = garage_and_two_identical_rooms();
  MergeConfig cfg;
  cfg.strategy = MergeStrategy::kSmmr;
  MergeEngine engine(cfg);
  std::mt19937 rng(11);
  double t = 0;
  const double pi = std::numbers::pi;

  test::ScriptedAgent a1, a2, a3;
  a1.id = 1;
  a1.T_W_A = test::planar(5, 5, 0);
  a2.id = 2;
  a2.T_W_A = test::planar(35, 25, -pi / 2);
  a3.id = 3;
  a3.T_W_A = test::planar(10, 5, 0.3);
  // Agent 1 drives the garage's loop of lanes.
  drive_from(engine, a1, {5, 5}, 0, {{35, 5}, {35, 25}, {10, 25}}, world, rng, &t);
  // Agent 2: down the x = 35 lane (true overlap with 1), then the room at y = 100.
  drive_from(engine, a2, {35, 25}, -pi / 2, {{35, 13}}, world, rng, &t);
  drive_from(engine, a2, {1, 104}, 0, {{24, 104}, {24, 112}}, world, rng, &t);
  // Agent 3: along the y = 5 lane (true overlap with 1), then the identical room at y = 200.
  drive_from(engine, a3, {10, 5}, 0.3, {{24, 5}}, world, rng, &t);
  drive_from(engine, a3, {1, 204}, 0, {{24, 204}, {24, 212}}, world, rng, &t);
  engine.update(t, {});

  const auto events = engine.take_events();
  int merged = 0, inconsistent = 0;
  for (const auto& e : events) {
    std::printf("t=%6.1f %-20s %u-%u reason=%s\n", e.time_s, to_string(e.kind), e.a.agent, e.b.agent, to_string(e.reason));
    if (e.kind == MergeEvent::Kind::kMerged) ++merged;
    if (e.kind == MergeEvent::Kind::kRejected && e.reason == RejectReason::kInconsistentCycle) ++inconsistent;
  }
  std::printf("place matches %llu, invalid sequences %llu\n", static_cast<unsigned long long>(engine.stats().place_matches),
              static_cast<unsigned long long>(engine.stats().sequences_invalid));
  // All three connections were detected; two are merged, the one closing the bad cycle is rejected.
  EXPECT_GE(engine.stats().candidates, 3u);
  EXPECT_EQ(merged, 2);
  EXPECT_EQ(inconsistent, 1);
  ASSERT_EQ(engine.submaps().size(), 1u);
  EXPECT_EQ(engine.submaps()[0].members.size(), 3u);
  // The sub-map's transforms are the true ones (M = A_1): the bad edge left no trace in them.
  for (const auto* a : {&a2, &a3}) {
    const auto in = engine.submap_of(a->id);
    ASSERT_TRUE(in.has_value());
    EXPECT_LT(translation_error(in->second, a1.T_W_A.inverse() * a->T_W_A), 0.2) << "agent " << int(a->id);
  }
}

}  // namespace
}  // namespace muitare::server::merge
