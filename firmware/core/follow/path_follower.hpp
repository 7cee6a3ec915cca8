// Pure-pursuit trajectory follower with speed, acceleration and yaw-rate limits (a pure core: pose
// and time step in, velocity command out, no I/O).
//
// Tracking: a lookahead point at arc length s_proj + L on the path (L = clamp(v * lookahead_time,
// min, max)); curvature k = 2 y_B / |p_B|^2 of the arc through it (Coulter 1992). Speed: the smallest
// of the configured / path limit, the lateral-acceleration limit sqrt(a_lat / |k|), the yaw-rate limit
// w_max / |k|, a braking profile to the goal sqrt(2 a_dec d) and to the next vertex, whose allowed
// speed comes from a backward pass over all later vertices (corner speed from the turn angle), then
// slewed by the accel / decel limits.
// Heading errors above turn_in_place_rad turn on the spot first. Reaching the last waypoint within
// goal_tolerance_m stops and completes the path. Vertices sharper than turn_in_place_rad are stops:
// the lookahead point waits at the vertex, the robot brakes to it, then turns on the spot (no corner
// cutting on hairpins).
//
// Paths are validated whole before they replace the current one (atomic replace): sequence newer than
// the last accepted one, 1..kMaxPathWaypoints waypoints, finite, within max_waypoint_coord_m, gaps
// below max_waypoint_gap_m. A rejected path leaves the current one untouched.
#pragma once

#include "firmware/config.hpp"
#include "firmware/core/agent_config.hpp"
#include "firmware/core/follow/path.hpp"
#include "shared/core/geometry.hpp"
#include "shared/core/status.hpp"

namespace muitare::firmware {

class PathFollower {
 public:
  Status configure(const FollowerConfig& cfg);

  // kOk (now following it), kStale (seq not newer), kMalformed / kOutOfRange (content). Pure check
  // first, then the swap, so a failure changes nothing.
  Status offer(const PathCommand& path);
  Status validate(const PathCommand& path) const;

  // One control step of dt_s seconds from the base pose in A_i.
  VelocityCommand step(const Pose2f& T_A_B, float dt_s);

  // Drops the path and commands zero from now on (watchdog, e-stop, no odometry). The sequence
  // number is kept, so an old path replayed afterwards is still stale.
  void stop();
  // Accepts the next path whatever its sequence number (the current one, if any, is kept): a new
  // server numbers its paths from 1 again.
  void forget_sequence() { has_seq_ = false; }

  bool active() const { return active_; }
  bool completed() const { return completed_; }
  uint32_t seq() const { return seq_; }
  bool has_seq() const { return has_seq_; }
  uint16_t segment() const { return seg_; }
  float cross_track_m() const { return cross_track_; }
  float last_forward_mps() const { return v_; }

 private:
  float corner_speed(float turn_rad) const;
  uint16_t next_stop(uint16_t from) const;

  FollowerConfig cfg_{};
  float v_max_ = 1.0f;
  // Current path and what is derived from it at acceptance.
  uint16_t n_ = 0;
  Waypoint wp_[config::kMaxPathWaypoints];
  float s_[config::kMaxPathWaypoints] = {};     // arc length at each waypoint
  float turn_[config::kMaxPathWaypoints] = {};  // absolute heading change at each waypoint
  // Squared speed allowed on arrival at each waypoint: its corner speed, and low enough to brake for
  // every later vertex (a backward pass at acceptance, so a control step is O(1) in the path length).
  float profile_v2_[config::kMaxPathWaypoints] = {};
  float path_speed_ = 0;
  uint32_t seq_ = 0;
  bool has_seq_ = false;
  bool active_ = false;
  bool completed_ = false;
  // Tracking state.
  uint16_t seg_ = 0;      // segment [seg_, seg_ + 1] the projection is on
  uint16_t stop_at_ = 0;  // next waypoint to stop at: the next vertex sharper than turn_in_place_rad,
                          // or the last one; the lookahead never passes it and the speed brakes to it
  float v_ = 0;       // last commanded forward speed
  float cross_track_ = 0;
};

}  // namespace muitare::firmware
