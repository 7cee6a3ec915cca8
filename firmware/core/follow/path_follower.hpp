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
  // Replaces the current path's geometry but keeps its sequence number (the safety layer's detour round
  // an obstacle, spliced into the server's path): the content checks of offer(), no sequence check.
  Status reshape(const PathCommand& path);
  // The current path's waypoints (after merging near-duplicates), and the index of the first one at
  // least ahead_m of path length beyond the last projection (count() - 1 when the path ends before).
  uint16_t count() const { return n_; }
  const Waypoint& waypoint(uint16_t i) const { return wp_[i]; }
  uint16_t index_ahead(float ahead_m) const {
    for (uint16_t i = seg_; i < n_; ++i)
      if (s_[i] >= s_proj_ + ahead_m) return i;
    return static_cast<uint16_t>(n_ > 0 ? n_ - 1 : 0);
  }

  // One control step of dt_s seconds from the base pose in A_i.
  VelocityCommand step(const Pose2f& T_A_B, float dt_s);

  // Safety layer: the forward speed is capped to this after the acceleration limits (a cap below the
  // current speed brakes harder than max_decel: an obstacle came closer than planned). Held until changed.
  void set_speed_cap(float cap_mps) { speed_cap_ = cap_mps >= 0.0f ? cap_mps : 0.0f; }
  // The speed state goes to zero (after a manoeuvre that overrode the follower's commands), so the
  // next steps accelerate from standstill.
  void reset_speed() { v_ = 0.0f; }
  // Curvature (1/m, counter-clockwise positive) of the arc the last step steered; 0 when turning on the spot.
  float curvature() const { return curvature_; }
  // The last step wanted to drive forward (creep included) but the speed cap held it below 0.05 m/s.
  bool held_by_cap() const { return active_ && !turning_in_place_ && wanted_mps_ > 0.05f && speed_cap_ < 0.05f; }
  // The last step's speed was lowered by the cap.
  bool capped() const { return capped_; }
  // Path length left to the last waypoint from the last step's projection (0 without a path).
  float remaining_m() const { return active_ && n_ > 0 ? s_[n_ - 1] - s_proj_ : 0.0f; }
  // Ends the current path as reached (an obstacle stands at its end: the safety layer stops short of it).
  void complete_here() {
    if (!active_) return;
    active_ = false;
    completed_ = true;
    v_ = 0.0f;
  }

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
  Status check_content(const PathCommand& path) const;
  void accept(const PathCommand& path);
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
  float s_proj_ = 0;  // arc length of the last projection
  // Safety layer interface.
  float speed_cap_ = 1e9f;
  float curvature_ = 0;
  float wanted_mps_ = 0;  // the speed the last step wanted before the cap
  bool turning_in_place_ = false;
  bool capped_ = false;
};

}  // namespace muitare::firmware
