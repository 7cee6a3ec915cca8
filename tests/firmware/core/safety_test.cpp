// The safety layer (firmware/core/safety/): the corridor on constructed obstacle points, the height band
// and the blind-zone memory on constructed scans, the recovery machine on constructed inputs, and whole
// agents in a ray-cast box world: a box in the corridor stops the robot before it, walls beside the
// path at the planner's clearance do not slow it, two robots head-on back off and report the path
// blocked instead of pressing on each other (and without the layer they collide: the scene can fail).
#include "firmware/core/agent.hpp"
#include "firmware/core/safety/blocked_recovery.hpp"
#include "firmware/core/safety/corridor.hpp"
#include "firmware/core/safety/obstacle_memory.hpp"
#include "firmware/core/safety/stall_detector.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "tests/firmware/support/box_world.hpp"
#include "tests/firmware/support/fake_bus.hpp"

namespace muitare::firmware {
namespace {

using testing::Box;
using testing::BoxWorld;
using testing::FakeServer;
using testing::Link;
using testing::RecordingDrive;
using testing::WorldRobot;

// ------------------------------------------------------------------------------------ corridor
std::vector<ObstaclePoint> line_of_points(float x0, float y0, float x1, float y1, float step = 0.1f) {
  std::vector<ObstaclePoint> out;
  const float len = std::hypot(x1 - x0, y1 - y0);
  const int n = std::max(1, static_cast<int>(len / step));
  for (int i = 0; i <= n; ++i) {
    const float u = static_cast<float>(i) / static_cast<float>(n);
    out.push_back(ObstaclePoint{x0 + u * (x1 - x0), y0 + u * (y1 - y0), 0});
  }
  return out;
}

TEST(Corridor, BoxAheadIsMeasuredFromTheBumperAndWallsBesideAreNot) {
  SafetyConfig cfg;
  // A box face 2 m ahead of the base, 0.5 m wide.
  auto pts = line_of_points(2.0f, -0.25f, 2.0f, 0.25f);
  Clearance c = corridor_clearance(pts.data(), pts.size(), Pose2f{0, 0, 0}, 0.0f, cfg);
  EXPECT_NEAR(c.ahead_m, 2.0f - cfg.front_m, 1e-4f);
  EXPECT_GT(c.ahead_points, 0);
  // Walls parallel to the path, 0.6 m either side (a 1.2 m passage; the planner's 0.5 m columns keep
  // a path at least this far from a wall it does not touch): outside the 0.4 m corridor.
  auto walls = line_of_points(-3, 0.6f, 3, 0.6f);
  auto right = line_of_points(-3, -0.6f, 3, -0.6f);
  walls.insert(walls.end(), right.begin(), right.end());
  c = corridor_clearance(walls.data(), walls.size(), Pose2f{0, 0, 0}, 0.0f, cfg);
  EXPECT_EQ(c.ahead_m, cfg.look_m);
  EXPECT_EQ(c.ahead_points, 0);
  EXPECT_EQ(c.behind_m, cfg.look_m);
  // The same walls at 0.35 m are in it (the robot's half width is 0.3 m).
  auto tight = line_of_points(0.5f, 0.35f, 3, 0.35f);
  c = corridor_clearance(tight.data(), tight.size(), Pose2f{0, 0, 0}, 0.0f, cfg);
  EXPECT_NEAR(c.ahead_m, 0.5f - cfg.front_m + 0.1f, 0.11f);
  // Behind: a box 1 m behind the base.
  auto back = line_of_points(-1.0f, -0.2f, -1.0f, 0.2f);
  c = corridor_clearance(back.data(), back.size(), Pose2f{0, 0, 0}, 0.0f, cfg);
  EXPECT_EQ(c.ahead_m, cfg.look_m);
  EXPECT_NEAR(c.behind_m, 1.0f - cfg.rear_m, 1e-4f);
}

TEST(Corridor, PoseAndHeadingAreApplied) {
  SafetyConfig cfg;
  // Robot at (5, 5) facing +y; box at (5, 7).
  auto pts = line_of_points(4.8f, 7.0f, 5.2f, 7.0f);
  const Clearance c = corridor_clearance(pts.data(), pts.size(), Pose2f{5, 5, static_cast<float>(M_PI) / 2}, 0.0f, cfg);
  EXPECT_NEAR(c.ahead_m, 2.0f - cfg.front_m, 1e-3f);
  const Clearance away = corridor_clearance(pts.data(), pts.size(), Pose2f{5, 5, 0}, 0.0f, cfg);
  EXPECT_EQ(away.ahead_m, cfg.look_m);
}

TEST(Corridor, ATurningArcSeesWhatItSweepsNotWhatIsStraightAhead) {
  SafetyConfig cfg;
  const float k = 1.0f;  // left turn, radius 1 m about (0, 1)
  // A point on the arc a quarter turn ahead: (1, 1), arc length pi / 2.
  std::vector<ObstaclePoint> on_arc{{1.0f, 1.0f, 0}};
  Clearance c = corridor_clearance(on_arc.data(), 1, Pose2f{0, 0, 0}, k, cfg);
  EXPECT_NEAR(c.ahead_m, static_cast<float>(M_PI) / 2 - cfg.front_m, 0.01f);
  // Straight ahead at 2 m: the arc is far from that point (1.28 m off its circle).
  std::vector<ObstaclePoint> ahead{{2.0f, -0.1f, 0}};
  c = corridor_clearance(ahead.data(), 1, Pose2f{0, 0, 0}, k, cfg);
  EXPECT_EQ(c.ahead_m, cfg.look_m);
  // Mirrored for a right turn.
  std::vector<ObstaclePoint> right{{1.0f, -1.0f, 0}};
  c = corridor_clearance(right.data(), 1, Pose2f{0, 0, 0}, -k, cfg);
  EXPECT_NEAR(c.ahead_m, static_cast<float>(M_PI) / 2 - cfg.front_m, 0.01f);
  c = corridor_clearance(right.data(), 1, Pose2f{0, 0, 0}, k, cfg);
  EXPECT_EQ(c.ahead_m, cfg.look_m);
  // Non-finite curvature is taken as straight, not as a crash or a free corridor.
  std::vector<ObstaclePoint> box{{1.5f, 0.0f, 0}};
  c = corridor_clearance(box.data(), 1, Pose2f{0, 0, 0}, std::nanf(""), cfg);
  EXPECT_NEAR(c.ahead_m, 1.5f - cfg.front_m, 1e-4f);
}

TEST(Corridor, StoppingSpeedStopsWithinTheGapAndGrowsWithClearance) {
  SafetyConfig cfg;
  EXPECT_EQ(stopping_speed(0.0f, cfg, 1.5f), 0.0f);
  EXPECT_EQ(stopping_speed(cfg.stop_gap_m, cfg, 1.5f), 0.0f);
  EXPECT_EQ(stopping_speed(std::nanf(""), cfg, 1.5f), 0.0f);
  float prev = 0.0f;
  for (float d = 0.3f; d < 3.0f; d += 0.1f) {
    const float v = stopping_speed(d, cfg, 1.5f);
    // Reaction distance plus braking distance fits in front of the gap.
    EXPECT_LE(v * cfg.reaction_s + v * v / 3.0f, d - cfg.stop_gap_m + 1e-4f);
    if (v > 0.0f) {
      EXPECT_GE(v, 0.1f);  // no crawling: zero or at least 0.1 m/s
    }
    EXPECT_GE(v, prev);
    prev = v;
  }
}

// ------------------------------------------------------------------------------ obstacle memory
// Points in the sensor frame of a robot whose sensor is 0.45 m above the base, base 0.27 m above the floor.
struct ScanBuilder {
  std::vector<LidarPoint> pts;
  void at_height(float x, float y, float h_above_floor) {
    LidarPoint p;
    p.x = x;
    p.y = y;
    p.z = h_above_floor - 0.72f;
    pts.push_back(p);
  }
};

Pose3f sensor_mount() {
  Pose3f m;
  m.t = Vec3f{0, 0, 0.45f};
  return m;
}

Pose3f pose_at(float x, float y, float yaw) {
  Pose3f p;
  p.t = Vec3f{x, y, 0};
  p.q = Quatf{std::cos(yaw / 2), 0, 0, std::sin(yaw / 2)};
  return p;
}

struct MemoryRig {
  SafetyConfig cfg;
  ScanFilterConfig scan_cfg;
  VoxelDownsampler ds;
  ObstacleMemory mem;
  AgentCounters counters;
  MemoryRig() {
    EXPECT_EQ(ds.configure(scan_cfg), Status::kOk);
    mem.configure(cfg, sensor_mount());
  }
  void add(const std::vector<LidarPoint>& pts, const Pose3f& T_A_B, TimeUs t) {
    ds.begin_scan();
    ds.add(pts.data(), pts.size(), counters.scan);
    mem.add_scan(ds, T_A_B, t, counters.safety);
  }
};

TEST(ObstacleMemory, KeepsTheHeightBandOnlyAndTheWindow) {
  MemoryRig r;
  ScanBuilder b;
  for (float y = -1.0f; y <= 1.0f; y += 0.05f) {
    b.at_height(2.0f, y, 0.02f);   // floor
    b.at_height(2.5f, y, 1.6f);    // overhang (a table top, a door lintel) above the band
    b.at_height(-1.5f, y, 0.40f);  // a box behind
    b.at_height(5.0f, y, 0.30f);   // beyond the window
  }
  for (float z = 0.15f; z <= 0.5f; z += 0.05f) b.at_height(1.5f, 0.0f, z);  // a box face ahead
  r.add(b.pts, pose_at(0, 0, 0), 100'000);
  ASSERT_GT(r.mem.size(), 0u);
  bool ahead = false, behind = false;
  for (size_t i = 0; i < r.mem.size(); ++i) {
    const ObstaclePoint& p = r.mem.points()[i];
    EXPECT_TRUE(std::fabs(p.x - 1.5f) < 0.15f || std::fabs(p.x + 1.5f) < 0.15f) << p.x << " " << p.y;
    ahead |= p.x > 0;
    behind |= p.x < 0;
  }
  EXPECT_TRUE(ahead);
  EXPECT_TRUE(behind);
  // Kept in A: the same scan from a robot at (10, 0) facing +y puts the box at (10, 1.5).
  MemoryRig s;
  s.add(b.pts, pose_at(10, 0, static_cast<float>(M_PI) / 2), 100'000);
  bool found = false;
  for (size_t i = 0; i < s.mem.size(); ++i) {
    const ObstaclePoint& p = s.mem.points()[i];
    if (std::fabs(p.x - 10.0f) < 0.15f && std::fabs(p.y - 1.5f) < 0.15f) found = true;
  }
  EXPECT_TRUE(found);
}

TEST(ObstacleMemory, AGentleRampAheadIsNotAnObstacle) {
  // A 9.5 degree ramp (the garage's) starting 1 m ahead, seen up to 3 m: height (x - 1) tan(9.5 deg).
  MemoryRig r;
  ScanBuilder b;
  for (float x = 1.0f; x <= 3.0f; x += 0.05f)
    for (float y = -0.6f; y <= 0.6f; y += 0.1f) b.at_height(x, y, (x - 1.0f) * 0.167f);
  r.add(b.pts, pose_at(0, 0, 0), 100'000);
  const Clearance c = corridor_clearance(r.mem.points(), r.mem.size(), Pose2f{0, 0, 0}, 0.0f, r.cfg);
  EXPECT_EQ(c.ahead_points, 0) << "the ramp would stop the robot";
  // A 0.4 m step at 1.5 m is one (0.3 m is not: the band's floor is 0.31 m there, and the planner
  // takes steps up to 0.35 m as traversable).
  MemoryRig s;
  ScanBuilder w;
  for (float y = -0.6f; y <= 0.6f; y += 0.1f) w.at_height(1.5f, y, 0.4f);
  s.add(w.pts, pose_at(0, 0, 0), 100'000);
  EXPECT_GT(corridor_clearance(s.mem.points(), s.mem.size(), Pose2f{0, 0, 0}, 0.0f, s.cfg).ahead_points, 0);
}

TEST(ObstacleMemory, RemembersWhatTheBlindZoneHidesAndForgetsWhatTheScanNoLongerSees) {
  MemoryRig r;
  ScanBuilder near_box, far_box;
  for (float z = 0.15f; z <= 0.4f; z += 0.05f) near_box.at_height(1.0f, 0.0f, z);
  for (float z = 0.15f; z <= 1.0f; z += 0.05f) far_box.at_height(2.5f, 0.0f, z);
  std::vector<LidarPoint> both = near_box.pts;
  both.insert(both.end(), far_box.pts.begin(), far_box.pts.end());
  r.add(both, pose_at(0, 0, 0), 100'000);
  const size_t n_both = r.mem.size();
  ASSERT_GE(n_both, 2u);
  // Next scan sees nothing (the near box is under the lowest beam now, the far one has gone).
  r.add({}, pose_at(0, 0, 0), 200'000);
  ASSERT_GE(r.mem.size(), 1u);
  for (size_t i = 0; i < r.mem.size(); ++i) EXPECT_NEAR(r.mem.points()[i].x, 1.0f, 0.15f);
  // Older than hold_us: gone too.
  r.add({}, pose_at(0, 0, 0), 200'000 + r.cfg.hold_us + 1000);
  EXPECT_EQ(r.mem.size(), 0u);
  // Capacity: a scan with more obstacle voxels than it holds keeps kMaxObstaclePoints, counts the rest.
  MemoryRig f;
  ScanBuilder many;
  for (float x = -2.5f; x <= 2.5f; x += 0.1f)
    for (float y = -2.5f; y <= 2.5f; y += 0.1f) many.at_height(x, y, 1.0f);
  f.add(many.pts, pose_at(0, 0, 0), 100'000);
  EXPECT_EQ(f.mem.size(), kMaxObstaclePoints);
  EXPECT_GT(f.counters.safety.points_dropped_full, 0u);
}

TEST(ObstacleMemory, HostileCentroidsDoNotEnter) {
  MemoryRig r;
  ScanBuilder b;
  b.at_height(1.0f, 0.0f, 0.3f);
  LidarPoint nan;
  nan.x = std::nanf("");
  nan.y = 0;
  nan.z = 0;
  b.pts.push_back(nan);  // the downsampler drops it; the memory never sees it
  r.add(b.pts, pose_at(0, 0, 0), 100'000);
  for (size_t i = 0; i < r.mem.size(); ++i) {
    EXPECT_TRUE(std::isfinite(r.mem.points()[i].x));
    EXPECT_TRUE(std::isfinite(r.mem.points()[i].y));
  }
}

// ---------------------------------------------------------------------------------- recovery
struct RecoveryRig {
  SafetyConfig cfg;
  BlockedRecovery rec;
  SafetyCounters c;
  TimeUs now = 0;
  explicit RecoveryRig(uint32_t seed = 1) { rec.configure(cfg, seed); }
  RecoveryOutput step(bool held, bool stalled = false, float moved = 0.0f, float behind = 2.0f) {
    RecoveryInput in;
    in.now = now;
    in.following = true;
    in.held = held;
    in.stalled = stalled;
    in.moved_m = moved;
    in.behind_m = behind;
    now += 20'000;
    return rec.step(in, c);
  }
};

TEST(BlockedRecovery, HeldLongEnoughBacksOffWaitsAndResumes) {
  RecoveryRig r;
  EXPECT_FALSE(r.step(true).override);
  EXPECT_EQ(r.rec.phase(), RecoveryPhase::kHeld);
  EXPECT_EQ(r.c.stops, 1u);
  // Held less than blocked_wait: nothing but holding.
  while (r.now < r.cfg.blocked_wait_us - 40'000) EXPECT_FALSE(r.step(true).override);
  // Then (within the wait's jitter) a back-off at backoff_mps.
  RecoveryOutput o;
  for (int i = 0; i < 200 && r.rec.phase() != RecoveryPhase::kBackingOff; ++i) o = r.step(true);
  ASSERT_EQ(r.rec.phase(), RecoveryPhase::kBackingOff);
  EXPECT_EQ(r.c.backoffs, 1u);
  o = r.step(true, false, 0.006f);
  EXPECT_TRUE(o.override);
  EXPECT_FLOAT_EQ(o.forward_mps, -r.cfg.backoff_mps);
  // Backed off backoff_m: stop and wait.
  for (int i = 0; i < 200 && r.rec.phase() == RecoveryPhase::kBackingOff; ++i) o = r.step(true, false, 0.006f);
  EXPECT_EQ(r.rec.phase(), RecoveryPhase::kWaiting);
  EXPECT_TRUE(o.override);
  EXPECT_EQ(o.forward_mps, 0.0f);
  const TimeUs waited_from = r.now;
  while (r.rec.phase() == RecoveryPhase::kWaiting) EXPECT_EQ(r.step(false).forward_mps, 0.0f);
  const TimeUs waited = r.now - waited_from;
  EXPECT_GE(waited, r.cfg.resume_delay_us);
  EXPECT_LE(waited, r.cfg.resume_delay_us + r.cfg.jitter_us + 40'000);
  EXPECT_FALSE(r.step(false).override);
  EXPECT_EQ(r.rec.phase(), RecoveryPhase::kFollowing);
}

TEST(BlockedRecovery, AClearedWayResumesWithoutBackingOff) {
  RecoveryRig r;
  r.step(true);
  r.step(true);
  EXPECT_EQ(r.rec.phase(), RecoveryPhase::kHeld);
  r.step(false);
  EXPECT_EQ(r.rec.phase(), RecoveryPhase::kFollowing);
  EXPECT_EQ(r.c.backoffs, 0u);
}

TEST(BlockedRecovery, AStallBacksOffAtOnceAndABlockedRearCutsItShort) {
  RecoveryRig r;
  r.step(false, true);
  EXPECT_EQ(r.rec.phase(), RecoveryPhase::kBackingOff);
  const RecoveryOutput o = r.step(false, false, 0.0f, 0.1f);  // rear corridor 0.1 m: below the stop gap
  EXPECT_EQ(o.forward_mps, 0.0f);
  EXPECT_EQ(r.rec.phase(), RecoveryPhase::kWaiting);
  EXPECT_EQ(r.c.backoffs_rear_blocked, 1u);
}

TEST(BlockedRecovery, ReportsThePathBlockedAfterMaxBackoffsWithoutProgress) {
  RecoveryRig r;
  int reports = 0;
  for (int round = 0; round < 10 && reports == 0; ++round) {
    for (int i = 0; i < 2000 && reports == 0; ++i) {
      const bool moving_back = r.rec.phase() == RecoveryPhase::kBackingOff;
      const RecoveryOutput o = r.step(r.rec.phase() != RecoveryPhase::kWaiting, false, moving_back ? 0.006f : 0.0f);
      if (o.report_blocked) ++reports;
    }
  }
  EXPECT_EQ(reports, 1);
  EXPECT_EQ(r.c.backoffs, r.cfg.max_backoffs + 1u);  // the reporting one backs off too
  EXPECT_EQ(r.rec.phase(), RecoveryPhase::kBackingOff);
  // Progress between back-offs resets the count: driving 2 m after each back-off never reports.
  RecoveryRig p;
  for (int round = 0; round < 6; ++round) {
    p.step(false, true);  // stall: back-off
    while (p.rec.phase() != RecoveryPhase::kFollowing) {
      const RecoveryOutput o = p.step(false, false, 0.006f);
      EXPECT_FALSE(o.report_blocked);
    }
    for (int i = 0; i < 100; ++i) p.step(false, false, 0.03f);  // 3 m of progress
  }
  EXPECT_EQ(p.c.backoffs, 6u);
}

TEST(BlockedRecovery, TheWaitDiffersBetweenNodesAndRepeatsForOneSeed) {
  auto wait_of = [](uint32_t seed) {
    RecoveryRig r(seed);
    r.step(false, true);
    while (r.rec.phase() == RecoveryPhase::kBackingOff) r.step(false, false, 0.01f);
    const TimeUs t0 = r.now;
    while (r.rec.phase() == RecoveryPhase::kWaiting) r.step(false);
    return r.now - t0;
  };
  EXPECT_EQ(wait_of(65537u * 1 ^ 7), wait_of(65537u * 1 ^ 7));
  int distinct = 0;
  const TimeUs first = wait_of(65537u * 1 ^ 7);
  for (uint32_t node = 2; node <= 6; ++node) distinct += wait_of(65537u * node ^ 7) != first;
  EXPECT_GE(distinct, 4);
}

TEST(StallDetector, PressedIsAStallAcceleratingIsNot) {
  SafetyConfig cfg;
  StallDetector s;
  s.configure(cfg);
  // Accelerating at 1 m/s^2 with the drive 60 ms behind: never a stall.
  for (int i = 0; i < 100; ++i) {
    const float cmd = std::min(1.5f, 0.02f * static_cast<float>(i));
    const float meas = std::max(0.0f, cmd - 0.06f);
    EXPECT_FALSE(s.step(cmd, meas, 20'000));
  }
  // Commanded 0.5 m/s, not moving: a stall after stall_time (plus the filter's lag).
  int onsets = 0;
  TimeUs t = 0;
  while (!s.stalled() && t < 3'000'000) {
    s.step(0.5f, 0.0f, 20'000);
    onsets += s.onset();
    t += 20'000;
  }
  EXPECT_TRUE(s.stalled());
  EXPECT_GE(t, cfg.stall_time_us);
  EXPECT_LE(t, cfg.stall_time_us + 600'000);
  EXPECT_EQ(onsets, 1);
  // Commanded zero: no stall.
  for (int i = 0; i < 100; ++i) s.step(0.0f, 0.0f, 20'000);
  EXPECT_FALSE(s.stalled());
  // A turn on the spot that does not turn (a corner swung into a teammate) is one too; one that turns is not.
  for (int i = 0; i < 100; ++i) EXPECT_FALSE(s.step(0.0f, 0.0f, 20'000, 1.0f, 0.9f));
  for (int i = 0; i < 100 && !s.stalled(); ++i) s.step(0.0f, 0.0f, 20'000, 1.0f, 0.0f);
  EXPECT_TRUE(s.stalled());
}


// ------------------------------------------------------------------------------ closed loop
// One agent per robot in a BoxWorld, each with its own link and fake server; paths in each robot's own
// frame A_i (origin and heading at its start).
struct Unit {
  Link link;
  RecordingDrive drive;
  FakeServer server;
  Agent agent;
  float x0 = 0, y0 = 0, yaw0 = 0;  // start pose in the world
  bool drive_stall = false;        // what the drive reports (Agent::on_drive_stall) every step
  Unit() : server(link.server_port, true), agent(link.agent_port, drive) {}
};

struct Scene {
  BoxWorld world;
  std::vector<std::unique_ptr<Unit>> units;
  TimeUs now = 0;
  float max_speed = 0;
  std::vector<float> min_gap_to_box;  // per robot: nearest front-bumper distance to box 0 seen

  void add_robot(float x, float y, float yaw, bool safety = true) {
    auto u = std::make_unique<Unit>();
    AgentConfig c;
    c.node_id = static_cast<uint8_t>(units.size() + 1);
    c.session = 11;
    c.auto_start = true;
    c.watchdog_us = 0;
    c.T_base_sensor.t = Vec3f{0, 0, WorldRobot::kSensorAboveBase};
    c.safety.enabled = safety;
    EXPECT_EQ(u->agent.init(c, now), Status::kOk);
    u->x0 = x;
    u->y0 = y;
    u->yaw0 = yaw;
    WorldRobot r;
    r.x = x;
    r.y = y;
    r.yaw = yaw;
    world.robots.push_back(r);
    units.push_back(std::move(u));
    min_gap_to_box.push_back(1e9f);
  }
  // Robot i's pose in its own frame A_i.
  Pose3f odometry(size_t i) const {
    const WorldRobot& r = world.robots[i];
    const Unit& u = *units[i];
    const float c = std::cos(u.yaw0), s = std::sin(u.yaw0), dx = r.x - u.x0, dy = r.y - u.y0;
    return pose_at(c * dx + s * dy, -s * dx + c * dy, r.yaw - u.yaw0);
  }
  void send_path(size_t i, std::vector<std::pair<float, float>> w) {
    protocol::Path p;
    p.agent = static_cast<uint8_t>(i + 1);
    p.session = 11;
    p.sequence = static_cast<uint32_t>(now / 1000 + 1);
    p.waypoint_count = static_cast<uint16_t>(w.size());
    for (size_t k = 0; k < w.size(); ++k) p.waypoints[k] = protocol::Waypoint{w[k].first, w[k].second, 0, 0};
    ASSERT_EQ(units[i]->server.send_path(p, now), Status::kOk);
  }
  void run(TimeUs until) {
    for (; now <= until; now += 1000) {
      for (size_t i = 0; i < units.size(); ++i) {
        world.robots[i].v = units[i]->drive.last_v;
        world.robots[i].w = units[i]->drive.last_w;
        max_speed = std::max(max_speed, std::fabs(units[i]->drive.last_v));
      }
      world.step(0.001f);
      for (size_t i = 0; i < units.size(); ++i) {
        Unit& u = *units[i];
        if (now % 10'000 == 0) u.agent.on_odometry(odometry(i), now);
        u.agent.on_drive_stall(u.drive_stall);
        if (now % 100'000 == 50'000) {
          const std::vector<LidarPoint> pts = world.scan(i);
          for (size_t k = 0; k < pts.size(); k += 256) u.agent.on_scan_chunk(pts.data() + k, std::min<size_t>(256, pts.size() - k), now);
          u.agent.on_end_of_scan(now);
        }
        u.agent.step(now);
        u.server.pump(now);
        if (!world.boxes.empty()) {
          const WorldRobot& r = world.robots[i];
          const float front = r.x + WorldRobot::kHalfLength * std::cos(r.yaw);
          min_gap_to_box[i] = std::min(min_gap_to_box[i], world.boxes[0].x0 - front);
        }
      }
    }
  }
};

TEST(SafetyScene, ABoxInTheCorridorStopsTheRobotBeforeItWithoutContactThenItGoesRound) {
  auto s = std::make_unique<Scene>();
  s->world.boxes.push_back(Box{5.0f, -0.25f, 0.0f, 5.5f, 0.25f, 0.5f});
  s->add_robot(0, 0, 0);
  s->run(50'000);
  s->send_path(0, {{0, 0}, {10, 0}});
  s->run(4'500'000);  // at 1.5 m/s the box is reached after ~3 s
  const AgentCounters& c = s->units[0]->agent.counters();
  EXPECT_EQ(s->world.contacts, 0);
  EXPECT_GE(c.safety.slowdowns, 1u);
  EXPECT_GT(s->min_gap_to_box[0], 0.1f);
  EXPECT_LT(s->min_gap_to_box[0], 0.6f);  // not paranoid: it drove up to the box
  EXPECT_GT(s->max_speed, 1.2f);          // and at speed until it had to brake
  s->run(25'000'000);
  EXPECT_GE(c.safety.detours, 1u);  // backed off, then found the way round it
  EXPECT_EQ(s->world.contacts, 0);
  EXPECT_EQ(c.follower.paths_completed, 1u);
  EXPECT_NEAR(s->world.robots[0].x, 10.0f, 0.3f);
  EXPECT_NEAR(s->world.robots[0].y, 0.0f, 0.3f);
  EXPECT_TRUE(s->units[0]->server.path_events.empty());
}

TEST(SafetyScene, ABlockedPassageStopsBacksOffAndReportsThePathBlocked) {
  // A 1.6 m passage (walls 0.8 m either side of the path) closed by a box: no way round.
  auto s = std::make_unique<Scene>();
  s->world.boxes.push_back(Box{5.0f, -0.8f, 0.0f, 5.5f, 0.8f, 0.5f});
  s->world.boxes.push_back(Box{1.0f, 0.8f, 0.0f, 8.0f, 1.0f, 2.0f});
  s->world.boxes.push_back(Box{1.0f, -1.0f, 0.0f, 8.0f, -0.8f, 2.0f});
  s->add_robot(0, 0, 0);
  s->run(50'000);
  s->send_path(0, {{0, 0}, {10, 0}});
  s->run(30'000'000);
  const SafetyCounters& c = s->units[0]->agent.counters().safety;
  EXPECT_EQ(s->world.contacts, 0);
  EXPECT_GE(c.stops, 1u);
  EXPECT_EQ(c.detours, 0u);
  EXPECT_GE(c.backoffs, c.paths_blocked * (s->units[0]->agent.config().safety.max_backoffs + 1u));
  EXPECT_EQ(c.paths_blocked, 1u);
  ASSERT_EQ(s->units[0]->server.path_events.size(), 1u);
  const protocol::PathEvent& e = s->units[0]->server.path_events[0];
  EXPECT_EQ(e.event, protocol::PathEventKind::kBlocked);
  EXPECT_EQ(e.session, 11);
  EXPECT_EQ(e.sequence, s->units[0]->agent.follower().seq());
  EXPECT_TRUE(e.reasons & protocol::kReasonObstacle);
  EXPECT_FALSE(s->units[0]->agent.follower().active());
  EXPECT_GT(s->min_gap_to_box[0], 0.1f);
}

TEST(SafetyScene, APathEndingAtAnObstacleEndsAsReachedShortOfIt) {
  // A viewpoint by a wall: the path's end would put the bumper 5 cm from the box face.
  auto s = std::make_unique<Scene>();
  s->world.boxes.push_back(Box{5.0f, -1.0f, 0.0f, 5.5f, 1.0f, 1.0f});
  s->add_robot(0, 0, 0);
  s->run(50'000);
  s->send_path(0, {{0, 0}, {4.5f, 0}});
  s->run(10'000'000);
  const AgentCounters& c = s->units[0]->agent.counters();
  EXPECT_EQ(s->world.contacts, 0);
  EXPECT_EQ(c.follower.paths_completed, 1u);
  EXPECT_EQ(c.safety.completed_short, 1u);
  EXPECT_EQ(c.safety.backoffs, 0u);
  EXPECT_TRUE(s->units[0]->server.path_events.empty());
  EXPECT_GT(s->min_gap_to_box[0], 0.1f);
}

TEST(SafetyScene, WithoutTheSafetyLayerTheSameRobotHitsTheBox) {
  auto s = std::make_unique<Scene>();
  s->world.boxes.push_back(Box{5.0f, -0.25f, 0.0f, 5.5f, 0.25f, 0.5f});
  s->add_robot(0, 0, 0, /*safety=*/false);
  s->run(50'000);
  s->send_path(0, {{0, 0}, {10, 0}});
  s->run(6'000'000);
  EXPECT_GE(s->world.contacts, 1);
}

TEST(SafetyScene, WallsAtThePlannersClearanceDoNotSlowTheRobot) {
  // A 1.2 m passage, 8 m long (walls 0.6 m either side of the path: a door of the planner's is 1.8 m).
  auto timed = [](bool walls, bool safety) {
    auto s = std::make_unique<Scene>();
    if (walls) {
      s->world.boxes.push_back(Box{2.0f, 0.6f, 0.0f, 10.0f, 0.8f, 2.0f});
      s->world.boxes.push_back(Box{2.0f, -0.8f, 0.0f, 10.0f, -0.6f, 2.0f});
    }
    s->add_robot(0, 0, 0, safety);
    s->run(50'000);
    s->send_path(s->units.size() - 1, {{0, 0}, {12, 0}});
    TimeUs done = 0;
    while (s->now < 20'000'000 && done == 0) {
      s->run(s->now + 100'000);
      if (s->units[0]->agent.counters().follower.paths_completed > 0) done = s->now;
    }
    EXPECT_EQ(s->world.contacts, 0);
    EXPECT_EQ(s->units[0]->agent.counters().safety.stops, 0u);
    return done;
  };
  const TimeUs free_run = timed(false, false);
  const TimeUs passage = timed(true, true);
  ASSERT_GT(free_run, 0u);
  ASSERT_GT(passage, 0u);
  EXPECT_LE(passage, free_run + 100'000) << "the walls slowed it: " << passage << " vs " << free_run;
}

TEST(SafetyScene, TwoRobotsHeadOnPassEachOtherOrReportBlockedInsteadOfPressing) {
  auto s = std::make_unique<Scene>();
  // Robot 1 at x = 0 facing +x, robot 2 at x = 8 facing -x; each told to drive 12 m straight ahead.
  s->add_robot(0, 0, 0);
  s->add_robot(8, 0, static_cast<float>(M_PI));
  s->run(50'000);
  s->send_path(0, {{0, 0}, {12, 0}});
  s->send_path(1, {{0, 0}, {12, 0}});
  for (int k = 0; k < 400; ++k) {
    s->run(s->now + 100'000);
  }
  const SafetyCounters& a = s->units[0]->agent.counters().safety;
  const SafetyCounters& b = s->units[1]->agent.counters().safety;
  // Closing at 3 m/s, each sees the other's 0.45 m chassis from about 2 m and brakes for it as for a
  // standing obstacle, so they may touch at walking pace; what must not happen is pressing: the stall
  // check backs them off within about a second of a touch.
  // Of 2 x 40,000 robot-steps; without the layer they are pressed for about 74,000 (next test).
  EXPECT_LE(s->world.contact_steps, 16'000) << "contacts " << s->world.contacts;
  // Each either got past the other (a detour) and finished its path, or gave the path back.
  for (size_t i = 0; i < 2; ++i) {
    const AgentCounters& c = s->units[i]->agent.counters();
    EXPECT_EQ(c.follower.paths_completed + c.safety.paths_blocked, 1u) << "robot " << i + 1;
  }
  EXPECT_GE(a.detours + b.detours + a.paths_blocked + b.paths_blocked, 1u);
  EXPECT_GT(s->world.robots[0].x, s->world.robots[1].x + 2.0f) << "they did not pass each other";
  // Never left pressed: apart at the end.
  EXPECT_FALSE(BoxWorld::overlap(s->world.robots[0], s->world.robots[1]));
}

TEST(SafetyScene, WithoutTheSafetyLayerTheyPressOnEachOther) {
  auto s = std::make_unique<Scene>();
  s->add_robot(0, 0, 0, false);
  s->add_robot(8, 0, static_cast<float>(M_PI), false);
  s->run(50'000);
  s->send_path(0, {{0, 0}, {12, 0}});
  s->send_path(1, {{0, 0}, {12, 0}});
  s->run(40'000'000);
  EXPECT_GE(s->world.contacts, 1);
  EXPECT_GT(s->world.contact_steps, 60'000);  // pressed from the meeting (after ~3 s) to the end
}

TEST(SafetyScene, AStalledDriveBacksOffEvenWhenTheLidarSeesNothing) {
  // An invisible obstacle (below the floor band: 8 cm high) the robot runs into: the stall check backs it off.
  auto s = std::make_unique<Scene>();
  s->world.boxes.push_back(Box{3.0f, -1.0f, 0.0f, 3.2f, 1.0f, 0.099f});
  s->add_robot(0, 0, 0);
  s->run(50'000);
  s->send_path(0, {{0, 0}, {10, 0}});
  s->run(8'000'000);
  const SafetyCounters& c = s->units[0]->agent.counters().safety;
  EXPECT_GE(s->world.contacts, 1);
  EXPECT_GE(c.stalls, 1u);
  EXPECT_GE(c.backoffs, 1u);
  EXPECT_EQ(c.stops, 0u);
}

TEST(SafetyScene, TheDrivesOwnStallReportBacksOffOnAClearWay) {
  // Nothing in the way and the wheels turn as commanded: only the drive's flag (a motor stall the
  // commanded-vs-measured check cannot see) says stalled, from 2 s to 2.6 s.
  for (bool flagged : {false, true}) {
    auto s = std::make_unique<Scene>();
    s->add_robot(0, 0, 0);
    s->run(50'000);
    s->send_path(0, {{0, 0}, {20, 0}});
    s->run(2'000'000);
    const float x_before = s->world.robots[0].x;
    EXPECT_GT(x_before, 1.0f) << "it drives";
    s->units[0]->drive_stall = flagged;
    s->run(2'600'000);
    s->units[0]->drive_stall = false;
    s->run(6'000'000);
    const SafetyCounters& c = s->units[0]->agent.counters().safety;
    if (flagged) {
      EXPECT_EQ(c.stalls, 1u) << "one stall onset";
      EXPECT_GE(c.backoffs, 1u);
    } else {
      EXPECT_EQ(c.stalls, 0u);
      EXPECT_EQ(c.backoffs, 0u);
    }
    EXPECT_EQ(c.stops, 0u);
  }
}

TEST(SafetyScene, ATurnOnTheSpotIntoABoxIsAStallAndBacksOff) {
  // The box touches the robot's front-left corner; the path turns left on the spot, swinging that corner in.
  auto s = std::make_unique<Scene>();
  s->world.boxes.push_back(Box{0.2f, 0.31f, 0.0f, 0.8f, 0.6f, 0.5f});
  s->add_robot(0, 0, 0);
  s->run(50'000);
  s->send_path(0, {{0, 0}, {-0.5f, 4.0f}});
  s->run(30'000'000);
  const AgentCounters& c = s->units[0]->agent.counters();
  EXPECT_GE(c.safety.stalls, 1u);
  EXPECT_GE(c.safety.backoffs, 1u);
  EXPECT_EQ(c.follower.paths_completed, 1u) << "backed off, it could turn and drive on; at " << s->world.robots[0].x << ","
                                            << s->world.robots[0].y << " stalls " << c.safety.stalls << " backoffs "
                                            << c.safety.backoffs << " blocked " << c.safety.paths_blocked << " detours "
                                            << c.safety.detours << " stops " << c.safety.stops << " active "
                                            << s->units[0]->agent.follower().active() << " v " << s->units[0]->drive.last_v << " w "
                                            << s->units[0]->drive.last_w << " phase " << to_string(s->units[0]->agent.recovery_phase())
                                            << " cap-held " << s->units[0]->agent.follower().held_by_cap() << " clearance "
                                            << s->units[0]->agent.clearance().ahead_m << " n " << s->units[0]->agent.follower().count();
}

TEST(SafetyScene, BadSafetyConfigurationsAreRefused) {
  Link link;
  RecordingDrive drive;
  auto agent = std::make_unique<Agent>(link.agent_port, drive);
  AgentConfig c;
  c.safety.half_width_m = 0;
  EXPECT_EQ(agent->init(c, 0), Status::kInvalidArgument);
  c = AgentConfig{};
  c.safety.look_m = std::nanf("");
  EXPECT_EQ(agent->init(c, 0), Status::kInvalidArgument);
  c = AgentConfig{};
  c.safety.max_height_m = 0.05f;  // below min_height_m
  EXPECT_EQ(agent->init(c, 0), Status::kInvalidArgument);
  c = AgentConfig{};
  c.safety.window_m = 100.0f;
  EXPECT_EQ(agent->init(c, 0), Status::kInvalidArgument);
  c = AgentConfig{};
  EXPECT_EQ(agent->init(c, 0), Status::kOk);
}

}  // namespace
}  // namespace muitare::firmware
