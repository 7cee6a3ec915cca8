// Teammates and blocked stretches as temporary obstacles (graph/keep_out.hpp, SubmapPlanner): the cost
// overlay itself (what it changes, that it puts everything back), and the planner on a constructed corridor
// loop: a teammate in the short way makes the plan go round; with the way round closed the plan stops short
// of a parked teammate instead of passing through it; a blocked stretch is avoided, then forgotten.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "server/explore/graph/keep_out.hpp"
#include "server/explore/submap_planner.hpp"
#include "server/explore/world/world_model.hpp"
#include "synthetic_world.hpp"

namespace muitare::explore {
namespace {

using test::Box;
using test::SyntheticWorld;

Box box(double x0, double y0, double x1, double y1, double z0, double z1) {
  Box b;
  b.center = Eigen::Vector3d((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2);
  b.half = Eigen::Vector3d(std::abs(x1 - x0) / 2, std::abs(y1 - y0) / 2, std::abs(z1 - z0) / 2);
  return b;
}

// A corridor loop: a 40 x 14 m floor with walls, a solid block x in [6, 34], y in [4, 10] in the middle: the
// south corridor (y 0..4) and the north one (y 10..14) join at the west and east ends. The south corridor
// narrows to 2 m (y 1..3) for x in [14, 18] (a robot there leaves no way past). north_closed adds a wall
// across the north corridor (then the south corridor is the only way east).
SyntheticWorld loop_world(bool north_closed) {
  SyntheticWorld w;
  w.boxes.push_back(box(-1, -1, 41, 15, -0.3, 0));
  w.boxes.push_back(box(-0.2, -0.2, 40.2, 0, 0, 3));
  w.boxes.push_back(box(-0.2, 14, 40.2, 14.2, 0, 3));
  w.boxes.push_back(box(-0.2, 0, 0, 14, 0, 3));
  w.boxes.push_back(box(40, 0, 40.2, 14, 0, 3));
  w.boxes.push_back(box(6, 4, 34, 10, 0, 3));
  w.boxes.push_back(box(14, 0, 18, 1, 0, 3));
  w.boxes.push_back(box(14, 3, 18, 4, 0, 3));
  if (north_closed) w.boxes.push_back(box(20, 10, 20.3, 14, 0, 3));
  w.interior = Eigen::AlignedBox2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(40, 14));
  return w;
}

ExploreConfig test_config() {
  ExploreConfig c;
  c.global_time_limit_ms = 60000;  // the routing stops on its iteration budget: the same on any machine
  c.global_max_iterations = 100;
  return c;
}

// Scans taken at ground points (sensor at sensor_height_m), given to the planner as agent `by`.
void scan_at(SubmapPlanner& planner, const SyntheticWorld& w, AgentId by, const std::vector<Eigen::Vector3d>& where) {
  test::Lidar lidar;
  for (const Eigen::Vector3d& p : where) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = p + Eigen::Vector3d(0, 0, planner.config().sensor_height_m);
    planner.add_scan(by, T, w.scan(T, lidar, planner.config().coverage_range_m, nullptr));
  }
}

// The loop mapped from the west end and both corridors up to x = 30: the east end is what is left to explore.
std::vector<Eigen::Vector3d> mapping_poses() {
  std::vector<Eigen::Vector3d> p;
  for (double x = 2; x <= 30; x += 4) p.emplace_back(x, 2, 0);
  for (double x = 2; x <= 30; x += 4) p.emplace_back(x, 12, 0);
  p.emplace_back(3, 7, 0);
  return p;
}

double min_distance_to(const std::vector<Eigen::Vector3d>& path, const Eigen::Vector3d& q) {
  double best = 1e300;
  for (size_t k = 0; k + 1 < path.size(); ++k) {
    const Eigen::Vector2d a = path[k].head<2>(), b = path[k + 1].head<2>(), c = q.head<2>();
    const Eigen::Vector2d d = b - a;
    const double t = d.squaredNorm() > 0 ? std::clamp((c - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    best = std::min(best, (a + t * d - c).norm());
  }
  if (path.size() == 1) best = (path[0].head<2>() - q.head<2>()).norm();
  return best;
}

// The path's first `length` metres (what the agent drives before the next few replans; the server sends
// 24 waypoints of it).
std::vector<Eigen::Vector3d> first_metres(const std::vector<Eigen::Vector3d>& path, double length) {
  std::vector<Eigen::Vector3d> out;
  double walked = 0;
  for (size_t k = 0; k < path.size() && walked <= length; ++k) {
    if (k > 0) walked += (path[k] - path[k - 1]).norm();
    out.push_back(path[k]);
  }
  return out;
}

const AgentPlan* plan_of(const PlanResult& r, AgentId a) {
  for (const AgentPlan& ap : r.agents)
    if (ap.agent == a) return &ap;
  return nullptr;
}

void print_path(const char* what, const std::vector<Eigen::Vector3d>& path) {
  std::printf("%s (%zu):", what, path.size());
  for (size_t k = 0; k < path.size(); k += std::max<size_t>(1, path.size() / 12))
    std::printf(" (%.1f,%.1f)", path[k].x(), path[k].y());
  if (!path.empty()) std::printf(" .. (%.1f,%.1f)", path.back().x(), path.back().y());
  std::printf("\n");
}

// --- The overlay --------------------------------------------------------------------------------------

Graph line_graph(int n) {  // 0 - 1 - ... - n-1, both directions, 1 m apart
  Graph g;
  for (int i = 0; i < n; ++i) g.pos.emplace_back(static_cast<float>(i), 0.f, 0.f);
  g.offsets.assign(1, 0);
  for (int i = 0; i < n; ++i) {
    for (int j : {i - 1, i + 1})
      if (j >= 0 && j < n) {
        g.targets.push_back(j);
        g.costs.push_back(1.f);
      }
    g.offsets.push_back(static_cast<int>(g.targets.size()));
  }
  return g;
}

TEST(KeepOut, NodePenaltyOnEveryEdgeInAndUndone) {
  Graph g = line_graph(5);
  const std::vector<float> before = g.costs;
  {
    ScopedEdgeCosts costs(g);
    EXPECT_EQ(costs.penalize_node(2, 10.f), 2) << "edges 1->2 and 3->2";
    EXPECT_EQ(costs.penalize_node(2, 5.f), 2) << "penalties add up";
    EXPECT_EQ(costs.penalize_node(-1, 5.f), 0);
    EXPECT_EQ(costs.penalize_node(99, 5.f), 0);
    EXPECT_EQ(costs.penalize_node(3, std::nanf("")), 0) << "a NaN penalty changes nothing";
    EXPECT_EQ(costs.penalize_node(3, -4.f), 0) << "nor a negative one";
    float len = 0;
    astar(g, 0, 4, &len);
    EXPECT_FLOAT_EQ(len, 4.f + 15.f);
    for (int e = g.offsets[2]; e < g.offsets[3]; ++e) EXPECT_FLOAT_EQ(g.costs[e], 1.f) << "edges out of 2 unchanged";
  }
  EXPECT_EQ(g.costs, before) << "every cost back at the end of the scope";
}

TEST(KeepOut, DiscOnTheTraversabilityGraphAndUndone) {
  // An open 12 x 12 m floor: the nodes within 1 m of (6, 6) cost more to enter, nothing else.
  SyntheticWorld w;
  w.boxes.push_back(box(-1, -1, 13, 13, -0.3, 0));
  const ExploreConfig cfg = test_config();
  WorldModel world(cfg);
  test::Lidar lidar;
  for (double x : {3.0, 9.0})
    for (double y : {3.0, 9.0}) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation() = Eigen::Vector3d(x, y, cfg.sensor_height_m);
      world.add_scan(T, w.scan(T, lidar, cfg.coverage_range_m, nullptr));
    }
  world.update();
  NavGraph nav = build_nav_graph(world);
  ASSERT_GT(nav.live_nodes(), 100);
  const std::vector<float> before = nav.graph.costs;
  const KeepOutDisc disc{Eigen::Vector3f(6, 6, 0), 1.0f, 1.0f, 1.0f};
  {
    ScopedEdgeCosts costs(nav.graph);
    const int held = costs.penalize_disc(nav, disc, 10.f, [](int) { return true; });
    EXPECT_GE(held, 9);
    EXPECT_LE(held, 16);  // pi r^2 / 0.25 m^2 = 12.6
    int changed = 0;
    for (size_t e = 0; e < nav.graph.targets.size(); ++e) {
      const int v = nav.graph.targets[e];
      if (v < 0) continue;
      if (nav.graph.costs[e] != before[e]) {
        ++changed;
        EXPECT_TRUE(disc.contains(nav.graph.pos[v])) << "only edges into the disc";
        EXPECT_FLOAT_EQ(nav.graph.costs[e], before[e] + 10.f);
      } else {
        EXPECT_FALSE(disc.contains(nav.graph.pos[v])) << "every edge into the disc";
      }
    }
    EXPECT_EQ(static_cast<size_t>(changed), costs.changed_edges());
    // A* across the floor goes round the disc.
    const int s = nav.find_node(Eigen::Vector3d(2, 6, 0), 1, 1, 2), t = nav.find_node(Eigen::Vector3d(10, 6, 0), 1, 1, 2);
    ASSERT_GE(s, 0);
    ASSERT_GE(t, 0);
    for (int v : astar(nav.graph, s, t)) EXPECT_FALSE(disc.contains(nav.graph.pos[v]));
    // A disc that keeps nothing, or lies off the map, or is not finite, changes nothing.
    EXPECT_EQ(costs.penalize_disc(nav, disc, 10.f, [](int) { return false; }), 0);
    EXPECT_EQ(costs.penalize_disc(nav, KeepOutDisc{Eigen::Vector3f(500, 500, 0), 1, 1, 1}, 10.f, [](int) { return true; }), 0);
    EXPECT_EQ(costs.penalize_disc(nav, KeepOutDisc{Eigen::Vector3f(NAN, 6, 0), 1, 1, 1}, 10.f, [](int) { return true; }), 0);
    EXPECT_EQ(costs.penalize_disc(nav, KeepOutDisc{Eigen::Vector3f(6, 6, 0), NAN, 1, 1}, 10.f, [](int) { return true; }), 0);
    EXPECT_EQ(costs.penalize_disc(nav, KeepOutDisc{Eigen::Vector3f(6, 6, 3), 1, 1, 1}, 10.f, [](int) { return true; }), 0)
        << "a disc a floor up holds no ground here";
    Graph other = line_graph(3);
    EXPECT_EQ(ScopedEdgeCosts(other).penalize_disc(nav, disc, 10.f, [](int) { return true; }), 0)
        << "a disc of another graph's nav graph is refused";
  }
  EXPECT_EQ(nav.graph.costs, before);
}

TEST(KeepOut, SegmentEntersDisc) {
  const KeepOutDisc d{Eigen::Vector3f(0, 0, 0), 1.0f, 0.5f, 0.5f};
  EXPECT_TRUE(segment_enters(d, Eigen::Vector3f(-5, 0.5f, 0), Eigen::Vector3f(5, 0.5f, 0)));
  EXPECT_FALSE(segment_enters(d, Eigen::Vector3f(-5, 1.5f, 0), Eigen::Vector3f(5, 1.5f, 0)));
  EXPECT_FALSE(segment_enters(d, Eigen::Vector3f(-5, 0, 3), Eigen::Vector3f(5, 0, 3))) << "another floor";
  EXPECT_TRUE(segment_enters(d, Eigen::Vector3f(0.2f, 0, 0), Eigen::Vector3f(0.2f, 0, 0)));
}

// Session 8, loop/3 mtare oracle with the firmware safety layer on: the only way past a parked teammate at
// (-36.25, 19.75) stepped from (-35.25, 20.25) to (-35.25, 19.75), a node exactly on the 1 m rim; judged with
// the full radius that step "entered" the disc, the way was refused at every plan and the agent held short of
// the teammate for good. Judged with the planner's inset (0.1 m, more than a grid step's chord dips in), a way
// along the rim passes and one through the disc still does not.
TEST(KeepOut, SegmentEntersDiscWithAnInsetLetsTheRimThroughNotTheInside) {
  const KeepOutDisc mate{Eigen::Vector3f(-36.25f, 19.75f, 0), 1.0f, 1.0f, 1.0f};
  const Eigen::Vector3f a(-35.25f, 20.25f, 0), b(-35.25f, 19.75f, 0);
  EXPECT_TRUE(segment_enters(mate, a, b)) << "the rim node counts as inside at the full radius";
  EXPECT_FALSE(segment_enters(mate, a, b, 0.1f));
  // A diagonal step between two nodes just outside the rim: its chord dips 7 cm in.
  const KeepOutDisc d{Eigen::Vector3f(0, 0, 0), 1.0f, 0.5f, 0.5f};
  const Eigen::Vector3f p(0.95f, 0.354f, 0), q(0.6f, 0.8f, 0);
  ASSERT_GT(p.head<2>().norm(), 1.0f);
  ASSERT_GE(q.head<2>().norm(), 1.0f);
  EXPECT_TRUE(segment_enters(d, p, q));
  EXPECT_FALSE(segment_enters(d, p, q, 0.1f));
  // Through the disc stays through; a negative inset is none; an inset beyond the radius leaves the centre.
  EXPECT_TRUE(segment_enters(d, Eigen::Vector3f(-5, 0.5f, 0), Eigen::Vector3f(5, 0.5f, 0), 0.1f));
  EXPECT_TRUE(segment_enters(d, a - mate.centre, b - mate.centre, -1.0f));
  EXPECT_TRUE(segment_enters(d, Eigen::Vector3f(-5, 0, 0), Eigen::Vector3f(5, 0, 0), 5.0f));
  EXPECT_FALSE(segment_enters(d, Eigen::Vector3f(-5, 0.01f, 0), Eigen::Vector3f(5, 0.01f, 0), 5.0f));
}


// --- The planner --------------------------------------------------------------------------------------

const AgentId kA = 1, kB = 2;

// Agent A at the west end of the south corridor and teammate B, exploring, in its wide part (4 m); the
// east end is left to explore. Independent planning (mTARE: each agent routes every cell, the case where
// the server planned one agent through the other): A's path keeps off B, passing beside it.
TEST(KeepOutPlanner, PathPassesBesideAnExploringTeammate) {
  const SyntheticWorld w = loop_world(false);
  for (bool on : {false, true}) {
    ExploreConfig cfg = test_config();
    cfg.teammates_as_obstacles = on;
    SubmapPlanner planner(cfg);
    const Eigen::Vector3d a(3, 2, 0), b(10, 2, 0);
    planner.set_agent_position(kA, a);
    planner.set_agent_position(kB, b);
    scan_at(planner, w, kA, mapping_poses());
    const std::vector<AgentId> ids{kA, kB};
    const PlanResult r = planner.plan(1.0, ids, PlanMode::kIndependent);
    const AgentPlan* pa = plan_of(r, kA);
    ASSERT_NE(pa, nullptr);
    print_path(on ? "A, teammates as obstacles" : "A, teammates ignored", pa->path_M);
    ASSERT_GE(pa->path_M.size(), 2u);
    // Later stretches of the route are planned again before A gets there (B moves on meanwhile).
    const std::vector<Eigen::Vector3d> ahead = first_metres(pa->path_M, 25);
    const double closest = min_distance_to(ahead, b);
    if (on) {
      EXPECT_GT(closest, cfg.teammate_keep_out_m) << "A's path passes through B";
      EXPECT_GT(ahead.back().x(), b.x() + 3) << "A still goes east, past B";
    } else {
      EXPECT_LT(closest, cfg.teammate_keep_out_m) << "the scene must make A's path pass B";
    }
  }
}

// The loop fully explored: B done at its start in the narrow part of the south corridor, A returning from
// the west end to its start at the east end (the short way home passes B).
struct ReturnScene {
  SubmapPlanner planner{test_config()};
  const Eigen::Vector3d a_start{37, 2, 0}, a{3, 2, 0}, b{16, 2, 0};
  const std::vector<AgentId> ids{kA, kB};
  double t = 1;
  PlanResult r;

  explicit ReturnScene(bool north_closed) {
    const SyntheticWorld w = loop_world(north_closed);
    planner.set_agent_position(kA, a_start);
    planner.set_agent_position(kB, b);
    std::vector<Eigen::Vector3d> everywhere;
    for (double x = 2; x <= 38; x += 3) everywhere.emplace_back(x, 2, 0), everywhere.emplace_back(x, 12, 0);
    everywhere.emplace_back(3, 7, 0);
    everywhere.emplace_back(37, 7, 0);
    scan_at(planner, w, kA, everywhere);
    // A tours the loop (so that every cell's approach is visited), then stands at the west end.
    for (const Eigen::Vector3d& p : everywhere) {
      if ((p - a_start).norm() < 2 * planner.config().arrival_radius_m) continue;  // not home yet
      planner.set_agent_position(kA, p);
      step();
    }
    planner.set_agent_position(kA, a);
    for (int k = 0; k < 20 && !r.exploration_complete; ++k) step();
  }
  void step() {
    r = planner.plan(t, ids, PlanMode::kCooperative);
    t += 1;
  }
};

// The short way home passes B, parked: A's path home goes round by the north corridor instead.
TEST(KeepOutPlanner, PathGoesRoundAParkedTeammate) {
  ReturnScene scene(false);
  ASSERT_TRUE(scene.r.exploration_complete) << "the constructed loop is fully scanned";
  scene.step();  // B is done (at its start) since the last plan
  const AgentPlan* pa = plan_of(scene.r, kA);
  const AgentPlan* pb = plan_of(scene.r, kB);
  ASSERT_NE(pa, nullptr);
  ASSERT_NE(pb, nullptr);
  EXPECT_EQ(pb->status, AgentStatus::kDone);
  EXPECT_EQ(pa->status, AgentStatus::kReturning);
  print_path("A returning, B parked in the short way", pa->path_M);
  ASSERT_FALSE(pa->path_M.empty());
  EXPECT_GT(min_distance_to(pa->path_M, scene.b), scene.planner.config().teammate_keep_out_m);
  EXPECT_GT(pa->path_M.back().x(), 30) << "A's path leads home";
  double north = 0;
  for (const Eigen::Vector3d& p : pa->path_M) north = std::max(north, p.y());
  EXPECT_GT(north, 10) << "by the north corridor";
}

// The only way home passes B, parked: A's path stops short of B rather than through it, and goes on once B
// has left.
TEST(KeepOutPlanner, PathStopsShortOfAParkedTeammate) {
  ReturnScene scene(true);
  ASSERT_TRUE(scene.r.exploration_complete) << "the constructed loop is fully scanned";
  scene.step();
  const AgentPlan* pa = plan_of(scene.r, kA);
  const AgentPlan* pb = plan_of(scene.r, kB);
  ASSERT_NE(pa, nullptr);
  ASSERT_NE(pb, nullptr);
  EXPECT_EQ(pb->status, AgentStatus::kDone);
  EXPECT_EQ(pa->status, AgentStatus::kReturning);
  print_path("A returning, B parked in the only way", pa->path_M);
  ASSERT_FALSE(pa->path_M.empty());
  const double keep_out = scene.planner.config().teammate_keep_out_m;
  EXPECT_GT(min_distance_to(pa->path_M, scene.b), 0.5 * keep_out) << "A's path goes into B";
  EXPECT_LT(pa->path_M.back().x(), scene.b.x()) << "A's path ends before B";
  EXPECT_GT(pa->path_M.back().x(), scene.b.x() - 3) << "... but close to it: it waits there";
  EXPECT_GE(scene.planner.keep_out_counters().paths_held_for_teammate, 1u);
  // B moves on (into the north corridor's west end): A's way home is open again.
  scene.planner.set_agent_position(kB, Eigen::Vector3d(3, 12, 0));
  scene.step();
  scene.step();
  pa = plan_of(scene.r, kA);
  ASSERT_NE(pa, nullptr);
  print_path("A returning, B gone", pa->path_M);
  ASSERT_FALSE(pa->path_M.empty());
  EXPECT_GT(pa->path_M.back().x(), 30) << "A's path leads home";
}

// A blocked stretch: the agent's next plans keep off the stretch ahead of where it gave up, for
// blocked_memory_s; then the plan is the one it would have been without the report.
TEST(KeepOutPlanner, BlockedStretchAvoidedThenForgotten) {
  const SyntheticWorld w = loop_world(false);
  const ExploreConfig cfg = test_config();
  SubmapPlanner blocked(cfg), control(cfg);
  const Eigen::Vector3d a(3, 2, 0);
  const std::vector<AgentId> ids{kA};
  for (SubmapPlanner* p : {&blocked, &control}) {
    p->set_agent_position(kA, a);
    scan_at(*p, w, kA, mapping_poses());
    p->plan(1.0, ids, PlanMode::kCooperative);
  }
  // Agent A gave up 1 m along its path.
  const PlanResult before = control.plan(2.0, ids, PlanMode::kCooperative);
  ASSERT_GE(before.agents[0].path_M.size(), 4u);
  blocked.plan(2.0, ids, PlanMode::kCooperative);
  EXPECT_FALSE(blocked.report_blocked(kB, a, 2.5)) << "an agent the planner does not know";
  EXPECT_FALSE(blocked.report_blocked(kA, Eigen::Vector3d(NAN, 0, 0), 2.5));
  EXPECT_FALSE(blocked.report_blocked(kA, Eigen::Vector3d(20, 7, 0), 2.5)) << "far from its last path";
  EXPECT_TRUE(blocked.report_blocked(kA, a, 2.5));
  EXPECT_EQ(blocked.keep_out_counters().blocked_stretches, 1u);
  EXPECT_EQ(blocked.keep_out_counters().blocked_without_path, 3u);
  // The stretch: 0.5 .. 1.5 m ahead along the path the agent had.
  std::vector<Eigen::Vector3d> stretch;
  {
    const auto& path = before.agents[0].path_M;
    double walked = 0;
    for (size_t k = 1; k < path.size() && walked < cfg.blocked_ahead_m; ++k) {
      walked += (path[k] - path[k - 1]).norm();
      if (walked >= cfg.blocked_start_m) stretch.push_back(path[k]);
    }
  }
  ASSERT_FALSE(stretch.empty());
  auto enters = [&](const std::vector<Eigen::Vector3d>& path) {
    for (const Eigen::Vector3d& c : stretch)
      if (min_distance_to(path, c) < 0.5 * cfg.blocked_radius_m) return true;
    return false;
  };
  const PlanResult with_r = blocked.plan(3.0, ids, PlanMode::kCooperative);
  const PlanResult without_r = control.plan(3.0, ids, PlanMode::kCooperative);
  print_path("blocked stretch in force", with_r.agents[0].path_M);
  print_path("no report", without_r.agents[0].path_M);
  EXPECT_EQ(blocked.keep_out_counters().blocked_in_force, 1);
  EXPECT_TRUE(enters(without_r.agents[0].path_M)) << "the test must be able to fail";
  EXPECT_FALSE(enters(with_r.agents[0].path_M)) << "the plan keeps off the stretch";
  ASSERT_FALSE(with_r.agents[0].path_M.empty());
  // Forgotten after blocked_memory_s: both planners plan alike again.
  const double later = 2.5 + cfg.blocked_memory_s + 0.5;
  const PlanResult a1 = blocked.plan(later, ids, PlanMode::kCooperative);
  const PlanResult b1 = control.plan(later, ids, PlanMode::kCooperative);
  EXPECT_EQ(blocked.keep_out_counters().blocked_in_force, 0);
  EXPECT_EQ(a1.agents[0].path_M, b1.agents[0].path_M);
}

}  // namespace
}  // namespace muitare::explore
