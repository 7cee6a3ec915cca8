#include "firmware/core/follow/path_follower.hpp"

#include "firmware/core/fw_math.hpp"

namespace muitare::firmware {
namespace {

constexpr float kCreepMps = 0.1f;          // floor of the braking profiles, so the robot never stalls short
constexpr float kTurnGainPerS = 2.0f;      // turn-in-place yaw rate per radian of heading error
constexpr float kMinSegmentM = 0.001f;     // consecutive waypoints closer than this are merged
constexpr uint16_t kProjectionWindow = 8;  // segments searched ahead of the current one

}  // namespace

Status PathFollower::configure(const FollowerConfig& cfg) {
  const float pos[] = {cfg.max_speed_mps, cfg.max_accel_mps2, cfg.max_decel_mps2, cfg.max_yaw_rate_rps,
                       cfg.max_lateral_accel_mps2, cfg.lookahead_min_m, cfg.lookahead_max_m,
                       cfg.goal_tolerance_m, cfg.turn_in_place_rad, cfg.max_waypoint_coord_m, cfg.max_waypoint_gap_m};
  for (float v : pos)
    if (!fmath::is_finite(v) || !(v > 0.0f)) return Status::kInvalidArgument;
  if (cfg.lookahead_max_m < cfg.lookahead_min_m || !(cfg.lookahead_time_s >= 0.0f)) return Status::kInvalidArgument;
  cfg_ = cfg;
  v_max_ = fmath::min(cfg.max_speed_mps, config::kTopSpeedMps);
  n_ = 0;
  active_ = completed_ = false;
  has_seq_ = false;
  seq_ = 0;
  v_ = 0;
  return Status::kOk;
}

Status PathFollower::validate(const PathCommand& p) const {
  if (has_seq_ && p.seq <= seq_) return Status::kStale;
  return check_content(p);
}

Status PathFollower::check_content(const PathCommand& p) const {
  if (p.count == 0 || p.count > config::kMaxPathWaypoints) return Status::kMalformed;
  if (!fmath::is_finite(p.speed_limit_mps) || p.speed_limit_mps < 0.0f) return Status::kMalformed;
  for (uint16_t i = 0; i < p.count; ++i)
    if (!fmath::is_finite(p.waypoints[i].speed_limit_mps) || p.waypoints[i].speed_limit_mps < 0.0f)
      return Status::kMalformed;
  const float lim = cfg_.max_waypoint_coord_m, gap2 = cfg_.max_waypoint_gap_m * cfg_.max_waypoint_gap_m;
  for (uint16_t i = 0; i < p.count; ++i) {
    const Waypoint& w = p.waypoints[i];
    if (!fmath::is_finite(w.x) || !fmath::is_finite(w.y)) return Status::kMalformed;
    if (fmath::abs(w.x) > lim || fmath::abs(w.y) > lim) return Status::kOutOfRange;
    if (i > 0) {
      const float dx = w.x - p.waypoints[i - 1].x, dy = w.y - p.waypoints[i - 1].y;
      if (dx * dx + dy * dy > gap2) return Status::kOutOfRange;
    }
  }
  return Status::kOk;
}

Status PathFollower::offer(const PathCommand& p) {
  const Status st = validate(p);
  if (st != Status::kOk) return st;
  accept(p);
  seq_ = p.seq;
  has_seq_ = true;
  return Status::kOk;
}

Status PathFollower::reshape(const PathCommand& p) {
  if (!active_) return Status::kEmpty;
  const Status st = check_content(p);
  if (st != Status::kOk) return st;
  const float v = v_;
  accept(p);
  v_ = v;  // the robot keeps its speed; the new geometry's limits apply from the next step
  return Status::kOk;
}

void PathFollower::accept(const PathCommand& p) {
  // Copy, merging near-duplicate waypoints (a zero-length segment has no direction).
  n_ = 0;
  for (uint16_t i = 0; i < p.count; ++i) {
    if (n_ > 0) {
      const float dx = p.waypoints[i].x - wp_[n_ - 1].x, dy = p.waypoints[i].y - wp_[n_ - 1].y;
      if (dx * dx + dy * dy < kMinSegmentM * kMinSegmentM) continue;
    }
    wp_[n_++] = p.waypoints[i];
  }
  s_[0] = 0.0f;
  turn_[0] = 0.0f;
  for (uint16_t i = 1; i < n_; ++i) {
    const float dx = wp_[i].x - wp_[i - 1].x, dy = wp_[i].y - wp_[i - 1].y;
    s_[i] = s_[i - 1] + fmath::sqrt(dx * dx + dy * dy);
    turn_[i] = 0.0f;
    if (i + 1 < n_) {
      const float h0 = fmath::atan2(dy, dx);
      const float h1 = fmath::atan2(wp_[i + 1].y - wp_[i].y, wp_[i + 1].x - wp_[i].x);
      turn_[i] = fmath::abs(fmath::wrap_pi(h1 - h0));
    }
  }
  path_speed_ = p.speed_limit_mps > 0.0f ? fmath::min(p.speed_limit_mps, v_max_) : v_max_;
  // Backward pass: the speed each waypoint may be reached with, so that every later corner (and the
  // end) can still be taken with the deceleration limit.
  profile_v2_[n_ - 1] = kCreepMps * kCreepMps;
  for (int i = n_ - 2; i >= 0; --i) {
    float vc = fmath::max(kCreepMps, corner_speed(turn_[i]));
    const float next_limit = wp_[i + 1].speed_limit_mps;  // on the segment leaving waypoint i
    if (next_limit > 0.0f) vc = fmath::min(vc, next_limit);
    const float reach = profile_v2_[i + 1] + 2.0f * cfg_.max_decel_mps2 * (s_[i + 1] - s_[i]);
    profile_v2_[i] = fmath::min(vc * vc, reach);
  }
  seg_ = 0;
  s_proj_ = 0.0f;
  stop_at_ = next_stop(0);
  active_ = true;
  completed_ = false;
}

void PathFollower::stop() {
  active_ = false;
  n_ = 0;
  v_ = 0.0f;
}

uint16_t PathFollower::next_stop(uint16_t from) const {
  for (uint16_t j = static_cast<uint16_t>(from + 1); j + 1 < n_; ++j)
    if (turn_[j] >= cfg_.turn_in_place_rad) return j;
  return static_cast<uint16_t>(n_ - 1);
}

float PathFollower::corner_speed(float turn) const {
  if (turn >= cfg_.turn_in_place_rad) return 0.0f;
  // Pure pursuit cuts a vertex of turn angle theta on an arc of radius about L / (2 sin(theta / 2)).
  const float k = 2.0f * fmath::sin(0.5f * turn) / cfg_.lookahead_min_m;
  if (k < 1e-6f) return path_speed_;
  return fmath::min(path_speed_, fmath::min(fmath::sqrt(cfg_.max_lateral_accel_mps2 / k), cfg_.max_yaw_rate_rps / k));
}

VelocityCommand PathFollower::step(const Pose2f& pose, float dt) {
  capped_ = false;
  turning_in_place_ = false;
  wanted_mps_ = 0.0f;
  if (!active_ || !fmath::is_finite(pose.x) || !fmath::is_finite(pose.y) || !fmath::is_finite(pose.yaw)) {
    v_ = 0.0f;
    return {};
  }
  if (!(dt > 0.0f) || dt > 1.0f) dt = 0.0f;  // a bad step size must not create speed

  // 1. Project the pose on the path, searching a few segments ahead of the current one.
  float s_proj = 0.0f, best_d2 = 0.0f;
  if (n_ == 1) {
    const float dx = pose.x - wp_[0].x, dy = pose.y - wp_[0].y;
    best_d2 = dx * dx + dy * dy;
  } else {
    uint16_t best = seg_;
    bool have = false;
    // Never project past the next stop: a path folding back on itself must not be skipped.
    const uint16_t end = static_cast<uint16_t>(seg_ + kProjectionWindow < stop_at_ ? seg_ + kProjectionWindow : stop_at_);
    for (uint16_t i = seg_; i < end; ++i) {
      const Waypoint& a = wp_[i];
      const Waypoint& b = wp_[i + 1];
      const float dx = b.x - a.x, dy = b.y - a.y, len = s_[i + 1] - s_[i];
      float t = ((pose.x - a.x) * dx + (pose.y - a.y) * dy) / (len * len);
      t = fmath::clamp(t, 0.0f, 1.0f);
      const float ex = a.x + t * dx - pose.x, ey = a.y + t * dy - pose.y;
      const float d2 = ex * ex + ey * ey;
      if (!have || d2 < best_d2) {
        have = true;
        best_d2 = d2;
        best = i;
        s_proj = s_[i] + t * len;
      }
    }
    seg_ = best;
  }
  cross_track_ = fmath::sqrt(best_d2);

  // 2. At the stop waypoint: the end completes the path; a sharp vertex is passed (turn on the spot).
  const Waypoint& stop = wp_[stop_at_];
  const float gx = stop.x - pose.x, gy = stop.y - pose.y;
  if ((n_ == 1 || seg_ + 1 == stop_at_) && gx * gx + gy * gy <= cfg_.goal_tolerance_m * cfg_.goal_tolerance_m) {
    if (stop_at_ == n_ - 1) {
      active_ = false;
      completed_ = true;
      v_ = 0.0f;
      return {};
    }
    seg_ = stop_at_;
    s_proj = s_[stop_at_];
    stop_at_ = next_stop(stop_at_);
  }
  const float remaining = s_[stop_at_] - s_proj;
  s_proj_ = s_proj;

  // 3. Lookahead point at arc length s_proj + L.
  const float L = fmath::clamp(v_ * cfg_.lookahead_time_s, cfg_.lookahead_min_m, cfg_.lookahead_max_m);
  float tx = wp_[stop_at_].x, ty = wp_[stop_at_].y;
  const float s_t = s_proj + L;
  for (uint16_t i = seg_; i < stop_at_; ++i) {
    if (s_[i + 1] >= s_t) {
      const float u = (s_t - s_[i]) / (s_[i + 1] - s_[i]);
      tx = wp_[i].x + u * (wp_[i + 1].x - wp_[i].x);
      ty = wp_[i].y + u * (wp_[i + 1].y - wp_[i].y);
      break;
    }
  }
  float c, s;
  fmath::sincos(pose.yaw, s, c);
  const float dx = tx - pose.x, dy = ty - pose.y;
  const float lx = c * dx + s * dy, ly = -s * dx + c * dy;
  const float alpha = fmath::atan2(ly, lx);

  VelocityCommand out;
  if (fmath::abs(alpha) > cfg_.turn_in_place_rad) {
    // 4a. Facing away: brake, then turn on the spot.
    v_ = fmath::max(0.0f, v_ - cfg_.max_decel_mps2 * dt);
    if (v_ > speed_cap_) {
      v_ = speed_cap_;
      capped_ = true;
    }
    turning_in_place_ = true;
    curvature_ = 0.0f;
    const float w = fmath::min(cfg_.max_yaw_rate_rps, kTurnGainPerS * fmath::abs(alpha));
    out.forward_mps = v_;
    out.yaw_rate_rps = alpha > 0.0f ? w : -w;
    return out;
  }

  // 4b. Pure pursuit arc and the speed it allows.
  const float d2 = fmath::max(lx * lx + ly * ly, 1e-6f);
  const float k = 2.0f * ly / d2;
  const float ak = fmath::abs(k);
  float v_des = path_speed_;
  const float seg_limit = wp_[n_ == 1 ? 0 : seg_ + 1].speed_limit_mps;
  if (seg_limit > 0.0f) v_des = fmath::min(v_des, seg_limit);
  if (ak > 1e-6f)
    v_des = fmath::min(v_des, fmath::min(fmath::sqrt(cfg_.max_lateral_accel_mps2 / ak), cfg_.max_yaw_rate_rps / ak));
  // Brake so as to arrive at the stop at creep speed within the goal tolerance.
  // One step of travel is subtracted: the speed chosen now is held for dt, so the profile is met at the
  // next step too (without it a 3 m/s approach arrives at ~0.5 m/s instead of creep).
  const float step_m = v_ * dt;
  const float to_stop = fmath::max(0.0f, remaining - cfg_.goal_tolerance_m - step_m);
  v_des = fmath::min(v_des, fmath::sqrt(kCreepMps * kCreepMps + 2.0f * cfg_.max_decel_mps2 * to_stop));
  if (n_ > 1 && seg_ + 1 < stop_at_) {
    const float dist = fmath::max(0.0f, s_[seg_ + 1] - s_proj - step_m);
    v_des = fmath::min(v_des, fmath::sqrt(profile_v2_[seg_ + 1] + 2.0f * cfg_.max_decel_mps2 * dist));
  }
  // 5. Acceleration limits, then the yaw-rate limit.
  v_ = fmath::clamp(v_des, fmath::max(0.0f, v_ - cfg_.max_decel_mps2 * dt), v_ + cfg_.max_accel_mps2 * dt);
  v_ = fmath::min(v_, config::kTopSpeedMps);
  wanted_mps_ = v_des;
  curvature_ = k;
  if (v_ > speed_cap_) {
    v_ = speed_cap_;
    capped_ = true;
  }
  out.forward_mps = v_;
  out.yaw_rate_rps = fmath::clamp(v_ * k, -cfg_.max_yaw_rate_rps, cfg_.max_yaw_rate_rps);
  return out;
}

}  // namespace muitare::firmware
