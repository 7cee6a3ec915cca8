// The corridor the robot is about to sweep, and how fast it may drive into it (a pure core: obstacle
// points and the pose in, distances out).
//
// Ahead: the footprint (half width + side margin) swept along the arc of curvature k the follower is
// steering (a straight strip for |k| < 0.02 1/m), from the front bumper up to look_m beyond it; the
// clearance is the arc length from the bumper to the nearest obstacle point inside it. Points beside
// the body (behind the front bumper) do not block forward motion; in-place turns are never limited.
// Behind: a straight strip from the rear bumper, for the back-off.
// Speed: the largest v that still stops stop_gap_m short of the obstacle after reaction_s at v and
// braking at the follower's deceleration: v t_r + v^2 / (2 a) <= clearance - stop_gap.
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/core/agent_config.hpp"
#include "firmware/core/safety/obstacle_memory.hpp"
#include "shared/core/geometry.hpp"

namespace muitare::firmware {

struct Clearance {
  float ahead_m = 0;    // bumper to the nearest obstacle along the arc; look_m when none
  float behind_m = 0;   // rear bumper to the nearest obstacle straight back; look_m when none
  uint16_t ahead_points = 0;  // obstacle points inside the forward corridor
};

Clearance corridor_clearance(const ObstaclePoint* points, size_t n, const Pose2f& T_A_B, float curvature,
                             const SafetyConfig& cfg);

// The speed that still stops stop_gap_m before an obstacle clearance_m ahead (0 when within the gap).
float stopping_speed(float clearance_m, const SafetyConfig& cfg, float decel_mps2);

}  // namespace muitare::firmware
