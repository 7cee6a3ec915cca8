// The pure-pursuit follower on a kinematic unicycle at 50 Hz: lines, arcs and sharp corners within
// stated errors, the speed / acceleration / yaw-rate limits, stop at the end, path validation (stale,
// malformed, oversized, out of range) and a fuzz of its inputs.
#include "firmware/core/follow/path_follower.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace muitare::firmware {
namespace {

constexpr float kDt = 0.02f;

struct TrackRun {
  float max_cross_track = 0;   // after the settling distance
  float max_speed = 0;
  float max_yaw_rate = 0;
  float max_accel = 0;         // |dv/dt| observed
  float min_speed_near = 1e9f; // lowest forward speed within 1 m of a marked vertex
  bool completed = false;
  float final_distance = 0;
  float final_speed = 1;
  float speed_before_stop = 1;
  int steps = 0;
};

PathCommand make_path(uint32_t seq, const std::vector<Waypoint>& w) {
  PathCommand p;
  p.seq = seq;
  p.count = static_cast<uint16_t>(w.size());
  for (size_t i = 0; i < w.size(); ++i) p.waypoints[i] = w[i];
  return p;
}

// Distance from a point to the polyline.
float distance_to(const std::vector<Waypoint>& w, float x, float y) {
  float best = 1e9f;
  for (size_t i = 0; i + 1 < w.size(); ++i) {
    const float dx = w[i + 1].x - w[i].x, dy = w[i + 1].y - w[i].y;
    float t = ((x - w[i].x) * dx + (y - w[i].y) * dy) / (dx * dx + dy * dy);
    t = std::fmin(1.0f, std::fmax(0.0f, t));
    best = std::fmin(best, std::hypot(w[i].x + t * dx - x, w[i].y + t * dy - y));
  }
  return best;
}

TrackRun simulate(PathFollower& f, const std::vector<Waypoint>& w, Pose2f pose, float settle_m,
             const std::vector<Waypoint>& vertices = {}, int max_steps = 20000) {
  TrackRun r;
  float v_prev = 0, travelled = 0;
  for (int i = 0; i < max_steps && f.active(); ++i) {
    const VelocityCommand c = f.step(pose, kDt);
    r.max_speed = std::fmax(r.max_speed, c.forward_mps);
    r.max_yaw_rate = std::fmax(r.max_yaw_rate, std::fabs(c.yaw_rate_rps));
    if (f.active()) r.max_accel = std::fmax(r.max_accel, std::fabs(c.forward_mps - v_prev) / kDt);
    else r.speed_before_stop = v_prev;  // the final step to zero, from creep speed
    v_prev = c.forward_mps;
    for (const Waypoint& v : vertices)
      if (std::hypot(pose.x - v.x, pose.y - v.y) < 1.0f) r.min_speed_near = std::fmin(r.min_speed_near, c.forward_mps);
    // Exact unicycle integration over the step.
    const float th = pose.yaw, dth = c.yaw_rate_rps * kDt;
    if (std::fabs(dth) < 1e-6f) {
      pose.x += c.forward_mps * kDt * std::cos(th);
      pose.y += c.forward_mps * kDt * std::sin(th);
    } else {
      const float R = c.forward_mps / c.yaw_rate_rps;
      pose.x += R * (std::sin(th + dth) - std::sin(th));
      pose.y -= R * (std::cos(th + dth) - std::cos(th));
    }
    pose.yaw = std::remainder(th + dth, 2.0f * static_cast<float>(M_PI));
    travelled += c.forward_mps * kDt;
    if (travelled > settle_m) r.max_cross_track = std::fmax(r.max_cross_track, distance_to(w, pose.x, pose.y));
    r.steps = i + 1;
  }
  r.completed = f.completed();
  r.final_distance = std::hypot(pose.x - w.back().x, pose.y - w.back().y);
  r.final_speed = f.step(pose, kDt).forward_mps;
  return r;
}

FollowerConfig fast_config() {
  FollowerConfig c;
  c.max_speed_mps = 3.0f;
  c.max_accel_mps2 = 1.5f;
  c.max_decel_mps2 = 2.0f;
  c.max_yaw_rate_rps = 1.5f;
  c.max_lateral_accel_mps2 = 1.5f;
  return c;
}

void expect_limits(const TrackRun& r, const FollowerConfig& c) {
  EXPECT_LE(r.max_speed, std::fmin(c.max_speed_mps, 3.0f) + 1e-5f);
  EXPECT_LE(r.max_yaw_rate, c.max_yaw_rate_rps + 1e-5f);
  EXPECT_LE(r.max_accel, std::fmax(c.max_accel_mps2, c.max_decel_mps2) + 1e-3f);
  EXPECT_TRUE(r.completed);
  EXPECT_LE(r.final_distance, c.goal_tolerance_m + 1e-3f);
  EXPECT_EQ(r.final_speed, 0.0f);
  EXPECT_LE(r.speed_before_stop, 0.1f + 1e-4f) << "arrives at creep speed";
}

TEST(PathFollower, TracksAStraightLineFromAnOffsetStart) {
  PathFollower f;
  const FollowerConfig c = fast_config();
  ASSERT_EQ(f.configure(c), Status::kOk);
  const std::vector<Waypoint> w = {{0, 0}, {30, 0}};
  ASSERT_EQ(f.offer(make_path(1, w)), Status::kOk);
  const TrackRun r = simulate(f, w, Pose2f{0, 0.5f, 0.3f}, 6.0f);
  expect_limits(r, c);
  EXPECT_LT(r.max_cross_track, 0.08f);  // stated: < 8 cm once settled (6 m)
  EXPECT_GT(r.max_speed, 2.9f);         // reaches top speed on a long line
}

TEST(PathFollower, TracksAnArc) {
  PathFollower f;
  const FollowerConfig c = fast_config();
  ASSERT_EQ(f.configure(c), Status::kOk);
  std::vector<Waypoint> w;
  const float R = 6.0f;
  for (int i = 0; i <= 60; ++i) {
    const float a = static_cast<float>(M_PI) * static_cast<float>(i) / 60.0f;  // half circle, ccw
    w.push_back({R * std::sin(a), R - R * std::cos(a)});
  }
  ASSERT_EQ(f.offer(make_path(1, w)), Status::kOk);
  const TrackRun r = simulate(f, w, Pose2f{0, 0, 0}, 1.0f);
  expect_limits(r, c);
  EXPECT_LT(r.max_cross_track, 0.15f);  // stated: < 15 cm on a 6 m radius at up to 3 m/s
  // Lateral acceleration limit: v <= sqrt(a_lat * R) = 3 m/s here; the cut radius is a bit smaller.
  EXPECT_LE(r.max_speed, 3.0f + 1e-5f);
}

TEST(PathFollower, TakesSharpCornersSlowlyAndStaysClose) {
  const FollowerConfig c = fast_config();
  struct Case {
    const char* name;
    std::vector<Waypoint> w;
    float max_error;
  };
  const std::vector<Case> cases = {
      {"90 deg", {{0, 0}, {10, 0}, {10, 10}}, 0.45f},
      {"135 deg", {{0, 0}, {10, 0}, {3, 7}}, 0.45f},
      {"hairpin 170 deg", {{0, 0}, {10, 0}, {0, 1.8f}}, 0.45f},
      {"zig-zag", {{0, 0}, {5, 0}, {5, 5}, {10, 5}, {10, 0}, {15, 0}}, 0.45f},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.name);
    PathFollower f;
    ASSERT_EQ(f.configure(c), Status::kOk);
    ASSERT_EQ(f.offer(make_path(1, k.w)), Status::kOk);
    std::vector<Waypoint> vertices(k.w.begin() + 1, k.w.end() - 1);
    const TrackRun r = simulate(f, k.w, Pose2f{0, 0, 0}, 0.0f, vertices);
    expect_limits(r, c);
    EXPECT_LT(r.max_cross_track, k.max_error);  // stated: < 45 cm at any corner up to a hairpin
    EXPECT_LT(r.min_speed_near, 0.5f * r.max_speed) << "slows for the corner";
  }
}

TEST(PathFollower, SingleWaypointDrivesThereAndStops) {
  PathFollower f;
  const FollowerConfig c = fast_config();
  ASSERT_EQ(f.configure(c), Status::kOk);
  const std::vector<Waypoint> w = {{-4, 3}};  // behind and to the left: turns in place first
  ASSERT_EQ(f.offer(make_path(1, w)), Status::kOk);
  const TrackRun r = simulate(f, w, Pose2f{0, 0, 0}, 1e9f);
  expect_limits(r, c);
}

TEST(PathFollower, RejectsStaleAndMalformedPathsKeepingTheCurrentOne) {
  PathFollower f;
  ASSERT_EQ(f.configure(FollowerConfig{}), Status::kOk);
  ASSERT_EQ(f.offer(make_path(5, {{0, 0}, {10, 0}})), Status::kOk);
  const Pose2f pose{1, 0, 0};
  const VelocityCommand before = f.step(pose, kDt);
  EXPECT_EQ(f.offer(make_path(5, {{0, 0}, {0, 10}})), Status::kStale);
  EXPECT_EQ(f.offer(make_path(4, {{0, 0}, {0, 10}})), Status::kStale);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(f.offer(make_path(6, {{0, 0}, {nan, 10}})), Status::kMalformed);
  EXPECT_EQ(f.offer(make_path(6, {{0, 0}, {1e7f, 10}})), Status::kOutOfRange);
  EXPECT_EQ(f.offer(make_path(6, {{0, 0}, {100, 0}})), Status::kOutOfRange);  // 100 m gap > 50 m
  PathCommand empty = make_path(6, {});
  EXPECT_EQ(f.offer(empty), Status::kMalformed);
  PathCommand huge = make_path(6, {{0, 0}});
  huge.count = config::kMaxPathWaypoints + 1;
  EXPECT_EQ(f.offer(huge), Status::kMalformed);
  PathCommand neg_speed = make_path(6, {{0, 0}, {1, 0}});
  neg_speed.waypoints[1].speed_limit_mps = -1;
  EXPECT_EQ(f.offer(neg_speed), Status::kMalformed);
  // Still on the seq-5 path, heading along +x.
  EXPECT_EQ(f.seq(), 5u);
  const VelocityCommand after = f.step(pose, kDt);
  EXPECT_GT(after.forward_mps, before.forward_mps - 1e-6f);
  EXPECT_NEAR(after.yaw_rate_rps, 0.0f, 1e-3f);
  // A newer valid one replaces it at once.
  EXPECT_EQ(f.offer(make_path(7, {{0, 0}, {0, 10}})), Status::kOk);
  EXPECT_EQ(f.seq(), 7u);
}

TEST(PathFollower, StopKeepsTheSequenceSoReplaysStayStale) {
  PathFollower f;
  ASSERT_EQ(f.configure(FollowerConfig{}), Status::kOk);
  ASSERT_EQ(f.offer(make_path(3, {{0, 0}, {10, 0}})), Status::kOk);
  f.stop();
  EXPECT_FALSE(f.active());
  EXPECT_EQ(f.step(Pose2f{}, kDt).forward_mps, 0.0f);
  EXPECT_EQ(f.offer(make_path(3, {{0, 0}, {10, 0}})), Status::kStale);
}

TEST(PathFollower, PerWaypointSpeedLimitIsObeyed) {
  PathFollower f;
  const FollowerConfig c = fast_config();
  ASSERT_EQ(f.configure(c), Status::kOk);
  std::vector<Waypoint> w = {{0, 0}, {20, 0}};
  w[1].speed_limit_mps = 0.8f;
  ASSERT_EQ(f.offer(make_path(1, w)), Status::kOk);
  const TrackRun r = simulate(f, w, Pose2f{0, 0, 0}, 0.0f);
  EXPECT_LE(r.max_speed, 0.8f + 1e-5f);
  EXPECT_TRUE(r.completed);
}

TEST(PathFollower, FuzzedPathsAndPosesNeverYieldUnsafeCommands) {
  std::mt19937 rng(2024);
  PathFollower f;
  const FollowerConfig c = fast_config();
  ASSERT_EQ(f.configure(c), Status::kOk);
  PathCommand p;
  for (int trial = 0; trial < 3000; ++trial) {
    // Random bytes into the whole command, then a plausible sequence number half the time.
    uint8_t* raw = reinterpret_cast<uint8_t*>(&p);
    for (size_t i = 0; i < sizeof p; ++i) raw[i] = static_cast<uint8_t>(rng());
    if (trial % 2 == 0) {
      p.seq = static_cast<uint32_t>(trial + 1);
      p.count = static_cast<uint16_t>(rng() % (config::kMaxPathWaypoints + 2));
      p.speed_limit_mps = 0;
      for (uint16_t i = 0; i < config::kMaxPathWaypoints; ++i)
        p.waypoints[i] = Waypoint{static_cast<float>(rng() % 2000) * 0.01f, static_cast<float>(rng() % 2000) * 0.01f, 0};
    }
    (void)f.offer(p);
    for (int s = 0; s < 20; ++s) {
      Pose2f pose{static_cast<float>(rng() % 4000) * 0.01f - 10, static_cast<float>(rng() % 4000) * 0.01f - 10,
                  static_cast<float>(rng() % 1000) * 0.01f - 5};
      if (rng() % 50 == 0) pose.yaw = std::numeric_limits<float>::quiet_NaN();
      const VelocityCommand v = f.step(pose, (rng() % 10 == 0) ? -1.0f : kDt);
      ASSERT_TRUE(std::isfinite(v.forward_mps) && std::isfinite(v.yaw_rate_rps));
      ASSERT_GE(v.forward_mps, 0.0f);
      ASSERT_LE(v.forward_mps, 3.0f);
      ASSERT_LE(std::fabs(v.yaw_rate_rps), c.max_yaw_rate_rps + 1e-5f);
    }
  }
}

}  // namespace
}  // namespace muitare::firmware

namespace muitare::firmware {
namespace {

TEST(PathFollower, DensePathsBrakeForCornersFarAhead) {
  // 128 waypoints 5 cm apart with a 60 degree bend near the end: the corner is ~60 vertices ahead
  // when braking must begin; the backward speed profile sees it.
  const FollowerConfig c = fast_config();
  PathFollower f;
  ASSERT_EQ(f.configure(c), Status::kOk);
  std::vector<Waypoint> w;
  for (int i = 0; i < 100; ++i) w.push_back({0.05f * static_cast<float>(i), 0});
  const Waypoint corner = w.back();
  for (int i = 1; i <= 28; ++i)
    w.push_back({corner.x + 0.05f * static_cast<float>(i) * 0.5f, 0.05f * static_cast<float>(i) * 0.866f});
  ASSERT_EQ(w.size(), config::kMaxPathWaypoints);
  ASSERT_EQ(f.offer(make_path(1, w)), Status::kOk);
  const TrackRun r = simulate(f, w, Pose2f{0, 0, 0}, 0.0f, {corner});
  expect_limits(r, c);
  EXPECT_LT(r.max_cross_track, 0.3f);
  EXPECT_LT(r.min_speed_near, 1.6f);  // corner speed for 60 degrees at a 0.6 m lookahead: ~1.3 m/s
}

}  // namespace
}  // namespace muitare::firmware
