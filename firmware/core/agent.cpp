#include "firmware/core/agent.hpp"

#include "firmware/core/fw_math.hpp"
#include "firmware/core/pose_math.hpp"
#include "shared/protocol/keyframe_codec.hpp"

namespace muitare::firmware {
namespace {

Quatf normalized(const Quatf& q) {
  const float inv = 1.0f / fmath::sqrt(norm2(q));
  return Quatf{q.w * inv, q.x * inv, q.y * inv, q.z * inv};
}

// Error flags for the heartbeat: what went wrong since the previous one.
uint8_t error_flags(const AgentCounters& now, const AgentCounters& before) {
  uint8_t f = 0;
  if (now.link.tx_failures != before.link.tx_failures) f |= protocol::kErrCanTx;
  if (now.link.isotp_errors != before.link.isotp_errors) f |= protocol::kErrIsoTp;
  if (now.follower.odometry_rejected != before.follower.odometry_rejected ||
      now.follower.odometry_timeouts != before.follower.odometry_timeouts)
    f |= protocol::kErrOdometry;
  if (now.keyframe.dropped_queue_full != before.keyframe.dropped_queue_full ||
      now.keyframe.dropped_stale != before.keyframe.dropped_stale || now.scan.dropped_budget != before.scan.dropped_budget)
    f |= protocol::kErrMemory;
  const auto rejected = [](const FollowerCounters& c) {
    return c.paths_rejected_malformed + c.paths_rejected_stale + c.paths_rejected_not_running + c.paths_rejected_session;
  };
  if (rejected(now.follower) != rejected(before.follower)) f |= protocol::kErrPathRejected;
  if (now.scan.chunks_out_of_order != before.scan.chunks_out_of_order) f |= protocol::kErrLidar;
  return f;
}

}  // namespace

const char* to_string(AgentState s) {
  switch (s) {
    case AgentState::kUninitialized: return "uninitialized";
    case AgentState::kIdle: return "idle";
    case AgentState::kExploring: return "exploring";
    case AgentState::kStopped: return "stopped";
    case AgentState::kWatchdogStop: return "watchdog-stop";
    case AgentState::kEmergencyStop: return "emergency-stop";
  }
  return "unknown";
}

Agent::Agent(can::Port& server_port, Drive& drive, TickSource* ticks)
    : port_(server_port), drive_(drive), ticks_(ticks) {}

namespace {
// A path that ends within this distance past the obstacle that holds the robot counts as reached.
constexpr float kGoalSlackM = 0.5f;
constexpr float kDetourPassedM = 0.6f;     // a detour is done this close to its second waypoint
constexpr float kDetourRoomM = 0.6f;       // bumper to obstacle needed to turn out of the way
constexpr float kDetourLookM = 2.0f;       // resuming with an obstacle this close ahead: try a detour
constexpr float kDetourMps = 0.8f;         // speed limit on the detour's side legs
constexpr TimeUs kDetourMaxUs = 20'000'000;
constexpr float kDetourPathNearM = 1.5f;   // a new path passing this close to the obstacle gets the detour too

bool valid(const SafetyConfig& s) {
  const float pos[] = {s.max_height_m, s.window_m, s.half_width_m, s.front_m, s.rear_m, s.look_m, s.backoff_mps};
  for (float v : pos)
    if (!fmath::is_finite(v) || !(v > 0.0f)) return false;
  const float nonneg[] = {s.base_height_m + 10.0f, s.min_height_m + 10.0f, s.ground_slope, s.blind_radius_m, s.side_margin_m,
                          s.stop_gap_m, s.reaction_s, s.stall_min_mps, s.stall_ratio, s.backoff_m, s.progress_reset_m};
  for (float v : nonneg)
    if (!fmath::is_finite(v) || !(v >= 0.0f)) return false;
  return s.max_height_m > s.min_height_m && s.window_m <= 20.0f;
}
}  // namespace

Status Agent::init(const AgentConfig& cfg, TimeUs now) {
  initialized_ = false;
  const Pose3f& m = cfg.T_base_sensor;
  if (!valid(cfg.safety)) return Status::kInvalidArgument;
  if (!plausible(m) || cfg.scan.max_range_m > 300.0f || cfg.link.bandwidth_bytes_per_s == 0 ||
      cfg.link.points_per_chunk > config::kPointsPerChunk ||
      static_cast<size_t>(cfg.link.points_per_chunk) * protocol::kMaxChunksPerKeyframe < config::kMaxKeyframePoints ||
      cfg.link.burst_bytes < protocol::keyframe_chunk_bytes(cfg.link.points_per_chunk) ||
      cfg.link.heartbeat_period_us == 0 || cfg.link.isotp_n_bs_us < 1000 ||
      (cfg.link.keyframe_stream && cfg.link.stream_frames_per_period == 0) ||
      (cfg.link.chunk_resend_rounds > 0 && cfg.link.chunk_ack_timeout_us < 1000) || !(cfg.keyframe.min_distance_m >= 0.0f) ||
      !(cfg.keyframe.min_rotation_rad >= 0.0f))
    return Status::kInvalidArgument;
  Status st = downsampler_.configure(cfg.scan);
  if (st == Status::kOk) st = follower_.configure(cfg.follower);
  if (st == Status::kOk) st = link_.configure(cfg);
  if (st != Status::kOk) return st;
  cfg_ = cfg;
  cfg_.T_base_sensor.q = normalized(m.q);
  selector_.configure(cfg.keyframe);
  outbox_.configure(cfg.keyframe.max_age_us);
  resend_ = ResendPolicy{};
  resend_.ack_timeout_us = cfg.link.chunk_ack_timeout_us;
  resend_.rounds = cfg.link.chunk_resend_rounds;
  bucket_.configure(cfg.link.bandwidth_bytes_per_s, cfg.link.burst_bytes, now);

  scheduler_.reset();
  const SchedulerConfig& s = cfg.scheduler;
  // Order matters within one step: receive first (fresh paths, e-stops), then control, then sending.
  st = scheduler_.add(s.link_period_us, s.link_budget_ticks, &Agent::link_task, this, nullptr);
  if (st == Status::kOk) st = scheduler_.add(s.control_period_us, s.control_budget_ticks, &Agent::control_task, this, nullptr);
  if (st == Status::kOk) st = scheduler_.add(s.keyframe_period_us, s.keyframe_budget_ticks, &Agent::keyframe_task, this, nullptr);
  // The safety task evaluates the corridor at the control rate; the control task of the next period
  // reads its result (20 ms old at most, inside SafetyConfig::reaction_s).
  if (st == Status::kOk) st = scheduler_.add(s.control_period_us, 0, &Agent::safety_task, this, nullptr);
  if (st != Status::kOk) return st;
  scheduler_.start(now);
  obstacles_.configure(cfg_.safety, cfg_.T_base_sensor);
  clearance_ = Clearance{cfg_.safety.look_m, cfg_.safety.look_m, 0};
  stall_.configure(cfg_.safety);
  recovery_.configure(cfg_.safety, static_cast<uint32_t>(cfg_.node_id) * 65537u ^ cfg_.session);
  follower_.set_speed_cap(1e9f);
  drive_stalled_ = was_stalled_ = was_capped_ = have_safety_pose_ = false;
  path_reasons_ = 0;
  detour_active_ = false;
  last_phase_ = RecoveryPhase::kFollowing;

  counters_ = AgentCounters{};
  counters_at_heartbeat_ = AgentCounters{};
  ingest_stats_ = TaskStats{};
  scan_open_ = false;
  have_chunk_stamp_ = false;
  have_odom_ = false;
  odom_stamp_ = 0;
  last_server_rx_ = now;  // the watchdog's grace period starts at boot
  watchdog_tripped_ = odom_tripped_ = estop_ = false;
  mode_ = cfg.auto_start ? Mode::kExploring : Mode::kIdle;
  init_time_ = now;
  next_heartbeat_ = now;
  next_pose_ = now;
  heartbeat_counter_ = 0;
  have_control_ = false;
  last_command_ = VelocityCommand{};
  next_keyframe_id_ = 0;
  path_accepted_ = false;
  have_keyframe_stamp_ = false;
  last_keyframe_stamp_ = 0;
  initialized_ = true;
  return Status::kOk;
}

AgentState Agent::state() const {
  if (!initialized_) return AgentState::kUninitialized;
  if (estop_) return AgentState::kEmergencyStop;
  if (watchdog_tripped_ || odom_tripped_) return AgentState::kWatchdogStop;
  switch (mode_) {
    case Mode::kIdle: return AgentState::kIdle;
    case Mode::kExploring: return AgentState::kExploring;
    case Mode::kStopped: return AgentState::kStopped;
  }
  return AgentState::kStopped;
}

// ---------------------------------------------------------------------------------------- inputs
void Agent::on_scan_chunk(const LidarPoint* points, size_t n, TimeUs stamp) {
  if (!initialized_) return;
  const uint32_t t0 = ticks_ != nullptr ? ticks_->now_ticks() : 0;
  ScanCounters& c = counters_.scan;
  ++c.chunks;
  if (points == nullptr) n = 0;
  if (have_chunk_stamp_ && stamp < last_chunk_stamp_) {
    ++c.chunks_out_of_order;
    c.points_in += static_cast<uint32_t>(n);
    c.dropped_out_of_order += static_cast<uint32_t>(n);
  } else {
    if (!scan_open_) {
      downsampler_.begin_scan();
      scan_open_ = true;
    }
    downsampler_.add(points, n, c);
    last_chunk_stamp_ = stamp;
    have_chunk_stamp_ = true;
  }
  ingest_stats_.record(ticks_ != nullptr ? ticks_->now_ticks() - t0 : 0, 0);
}

void Agent::on_end_of_scan(TimeUs stamp) {
  if (!initialized_) return;
  const uint32_t t0 = ticks_ != nullptr ? ticks_->now_ticks() : 0;
  ++counters_.scan.scans;
  if (!scan_open_) downsampler_.begin_scan();  // a scan without chunks: an empty keyframe if selected
  scan_open_ = false;                          // the grid stays readable until the next chunk
  KeyframeCounters& k = counters_.keyframe;
  // No path yet this session: the server may not have this agent's map (its first keyframe lost), so
  // one keyframe every unplanned_keyframe_us even standing still, until a plan arrives.
  const TimeUs unplanned = cfg_.keyframe.unplanned_keyframe_us;
  if (!path_accepted_ && unplanned != 0 && have_keyframe_stamp_ && stamp >= last_keyframe_stamp_ &&
      stamp - last_keyframe_stamp_ >= unplanned)
    selector_.force_next();
  if (cfg_.safety.enabled && have_odom_) obstacles_.add_scan(downsampler_, T_A_B_, stamp, counters_.safety);
  const bool forced = selector_.forced();
  if (!have_odom_) {
    ++k.skipped_no_pose;
  } else if (!selector_.select(T_A_B_)) {
    ++k.skipped_no_motion;
  } else {
    ++k.made;
    if (forced) ++k.made_without_motion;
    last_keyframe_stamp_ = stamp;
    have_keyframe_stamp_ = true;
    KeyframeRecord& r = outbox_.reserve(k);
    r.points_per_chunk = cfg_.link.points_per_chunk;
    r.stream = streams_keyframes();
    r.id = next_keyframe_id_++;
    r.stamp_us = stamp;
    r.T_A_S = compose(T_A_B_, cfg_.T_base_sensor);
    r.T_A_S.q = normalized(r.T_A_S.q);
    const size_t n = downsampler_.voxel_count();
    for (size_t i = 0; i < n; ++i) {
      const Vec3f p = downsampler_.centroid(i);
      r.points[i] = QuantizedPoint{quantize_axis(p.x), quantize_axis(p.y), quantize_axis(p.z)};
    }
    r.count = static_cast<uint16_t>(n);
    outbox_.push();
  }
  ingest_stats_.record(ticks_ != nullptr ? ticks_->now_ticks() - t0 : 0, 0);
}

void Agent::on_odometry(const Pose3f& T_A_B, TimeUs stamp) {
  if (!initialized_) return;
  if (!plausible(T_A_B) || (have_odom_ && stamp < odom_stamp_)) {
    ++counters_.follower.odometry_rejected;
    return;
  }
  T_A_B_ = T_A_B;
  odom_stamp_ = stamp;
  have_odom_ = true;
}

void Agent::emergency_stop() {
  if (!initialized_) return;
  if (!estop_) ++counters_.follower.emergency_stops;
  estop_ = true;
  follower_.stop();
  last_command_ = VelocityCommand{};
  drive_.command(0.0f, 0.0f);  // at once, not at the next control period
}

void Agent::step(TimeUs now) {
  if (initialized_) scheduler_.run_due(now, ticks_);
}

// ----------------------------------------------------------------------------------------- tasks
void Agent::link_task(void* self, TimeUs now) { static_cast<Agent*>(self)->run_link(now); }
void Agent::control_task(void* self, TimeUs now) { static_cast<Agent*>(self)->run_control(now); }
void Agent::keyframe_task(void* self, TimeUs now) { static_cast<Agent*>(self)->run_keyframe(now); }
void Agent::safety_task(void* self, TimeUs now) { static_cast<Agent*>(self)->run_safety(now); }

void Agent::run_safety(TimeUs) {
  if (!cfg_.safety.enabled || !have_odom_) return;
  clearance_ = corridor_clearance(obstacles_.points(), obstacles_.size(), planar(T_A_B_), follower_.curvature(), cfg_.safety);
  follower_.set_speed_cap(stopping_speed(clearance_.ahead_m, cfg_.safety, cfg_.follower.max_decel_mps2));
}

bool Agent::try_detour(const Pose2f& pose, TimeUs now) {
  const SafetyConfig& sc = cfg_.safety;
  const float obstacle_m = clearance_.ahead_m + sc.front_m;
  float sn, cs;
  fmath::sincos(pose.yaw, sn, cs);
  const uint16_t j = follower_.index_ahead(obstacle_m + 1.0f + 2.0f * sc.rear_m + 1.0f);
  const DetourPlan d = plan_detour(obstacles_.points(), obstacles_.size(), pose, obstacle_m, follower_.waypoint(j), sc);
  if (!d.found) return false;
  detour_w1_ = d.w1;
  detour_w2_ = d.w2;
  detour_obstacle_ = ObstaclePoint{pose.x + cs * obstacle_m, pose.y + sn * obstacle_m, 0};
  if (!splice_detour(pose, j, true)) return false;
  detour_active_ = true;
  detour_until_ = now + kDetourMaxUs;
  ++counters_.safety.detours;
  return true;
}

// The current path becomes: here -> (w1) -> w2 -> the path from rejoin_index on, same sequence number.
bool Agent::splice_detour(const Pose2f& pose, uint16_t j, bool with_w1) {
  PathCommand& p = path_cmd_;
  p.seq = follower_.seq();
  p.speed_limit_mps = 0.0f;
  uint16_t n = 0;
  p.waypoints[n++] = Waypoint{pose.x, pose.y, 0.0f};
  if (with_w1) p.waypoints[n++] = Waypoint{detour_w1_.x, detour_w1_.y, kDetourMps};
  p.waypoints[n++] = Waypoint{detour_w2_.x, detour_w2_.y, kDetourMps};
  for (uint16_t i = j; i < follower_.count() && n < config::kMaxPathWaypoints; ++i) p.waypoints[n++] = follower_.waypoint(i);
  p.count = n;
  return follower_.reshape(p) == Status::kOk;
}

// After the follower's step: stall check, then the recovery machine, which may replace the command.
VelocityCommand Agent::apply_safety(const VelocityCommand& cmd, TimeUs now, TimeUs dt_us) {
  SafetyCounters& c = counters_.safety;
  const Pose2f pose = planar(T_A_B_);
  float moved = 0.0f, forward_mps = 0.0f, yaw_rps = 0.0f;
  if (have_safety_pose_ && dt_us > 0) {
    const float dx = pose.x - safety_pose_.x, dy = pose.y - safety_pose_.y;
    float sn, cs;
    fmath::sincos(pose.yaw, sn, cs);
    moved = fmath::sqrt(dx * dx + dy * dy);
    const float dt = static_cast<float>(static_cast<uint32_t>(dt_us)) * 1e-6f;
    forward_mps = (cs * dx + sn * dy) / dt;
    yaw_rps = fmath::wrap_pi(pose.yaw - safety_pose_.yaw) / dt;
  }
  safety_pose_ = pose;
  have_safety_pose_ = true;
  // The command of the previous step is what the drive executed during this one.
  const bool stalled =
      stall_.step(last_command_.forward_mps, forward_mps, dt_us, last_command_.yaw_rate_rps, yaw_rps) || drive_stalled_;
  if (stalled && !was_stalled_) ++c.stalls;
  was_stalled_ = stalled;
  if (follower_.capped() && !was_capped_) ++c.slowdowns;
  was_capped_ = follower_.capped();
  bool held = follower_.held_by_cap();
  if (detour_active_) {
    const float dx = detour_w2_.x - pose.x, dy = detour_w2_.y - pose.y;
    if (dx * dx + dy * dy < kDetourPassedM * kDetourPassedM || now >= detour_until_ || !follower_.active()) detour_active_ = false;
  }
  if (held && follower_.remaining_m() <= clearance_.ahead_m + kGoalSlackM) {
    // The path ends at (or just past) what holds the robot: a viewpoint by a wall. That is arrival.
    follower_.complete_here();
    ++counters_.follower.paths_completed;
    ++c.completed_short;
    held = false;
  }
  // Held afresh (or again after a back-off), no detour under way: look for a way round before waiting and
  // backing off, if there is room to turn (else the back-off makes it; a detour is dropped by a back-off).
  // After a back-off, as the path resumes with the obstacle still ahead, is the other moment to look.
  if (recovery_.phase() == RecoveryPhase::kBackingOff) detour_active_ = false;
  const bool resuming = last_phase_ == RecoveryPhase::kWaiting && recovery_.phase() == RecoveryPhase::kFollowing &&
                        follower_.active() && clearance_.ahead_m < kDetourLookM;
  last_phase_ = recovery_.phase();
  if ((held || resuming) && !detour_active_ && recovery_.phase() == RecoveryPhase::kFollowing &&
      clearance_.ahead_m >= kDetourRoomM && try_detour(pose, now))
    held = false;
  if (held) path_reasons_ |= protocol::kReasonObstacle;
  if (stalled && follower_.active()) path_reasons_ |= protocol::kReasonStall;

  RecoveryInput in;
  in.now = now;
  in.following = follower_.active();
  in.held = held;
  in.stalled = stalled;
  in.moved_m = moved;
  in.behind_m = clearance_.behind_m;
  const RecoveryOutput out = recovery_.step(in, c);
  if (out.report_blocked) {
    protocol::PathEvent ev;
    ev.sequence = follower_.seq();
    ev.event = protocol::PathEventKind::kBlocked;
    ev.reasons = path_reasons_;
    ev.backoffs = cfg_.safety.max_backoffs;
    ev.session = cfg_.session;
    ++c.paths_blocked;
    if (!link_.send_path_event(port_, ev, counters_.link)) ++c.blocked_reports_failed;
    follower_.stop();  // the sequence stays: only a newer path is taken
    path_reasons_ = 0;
  }
  if (!out.override) return cmd;
  follower_.reset_speed();  // after the manoeuvre, accelerate from standstill
  stall_.reset();
  VelocityCommand o;
  o.forward_mps = out.forward_mps;
  return o;
}

void Agent::run_link(TimeUs now) {
  link_.receive(port_, now, inbox_, counters_.link);
  if (inbox_.server_heard) last_server_rx_ = now;
  counters_.follower.paths_rejected_malformed += inbox_.bad_messages;
  for (const protocol::ControlCommand& cmd : inbox_.commands) handle_command(cmd, now);
  handle_keyframe_acks();
  if (inbox_.path != nullptr) handle_path(*inbox_.path, now);
  if (now >= next_heartbeat_) {
    send_heartbeat(now);
    next_heartbeat_ += cfg_.link.heartbeat_period_us;
    if (next_heartbeat_ <= now) next_heartbeat_ = now + cfg_.link.heartbeat_period_us;
  }
  if (cfg_.link.pose_period_us != 0 && have_odom_ && now >= next_pose_) {
    // The cheap "where is it now" for the server's planner (keyframes carry the exact pose).
    protocol::OdometryPose pose;
    pose.x = T_A_B_.t.x;
    pose.y = T_A_B_.t.y;
    pose.z = T_A_B_.t.z;
    pose.yaw = yaw_of(T_A_B_.q);
    pose.stamp_ms = static_cast<uint32_t>(odom_stamp_ / 1000u);
    link_.send_pose(port_, pose, counters_.link);
    next_pose_ += cfg_.link.pose_period_us;
    if (next_pose_ <= now) next_pose_ = now + cfg_.link.pose_period_us;
  }
}

void Agent::handle_command(const protocol::ControlCommand& cmd, TimeUs now) {
  protocol::Ack ack;
  ack.acked_type = protocol::MsgType::kControlCommand;
  ack.seq = cmd.seq;
  FollowerCounters& f = counters_.follower;
  // An emergency stop is obeyed whatever session it names: stopping is always safe.
  if (cmd.command == protocol::Command::kEmergencyStop) {
    emergency_stop();
    ++f.commands_accepted;
  } else if (cmd.session != 0 && cmd.session != cfg_.session) {
    ack.code = Status::kStale;
    ++f.commands_rejected;
  } else {
    switch (cmd.command) {
      case protocol::Command::kStart:
      case protocol::Command::kReturnHome:  // the way home comes as a path (kPathReturnHome)
        if (estop_) {
          ack.code = Status::kBusy;
        } else {
          // Idempotent: the server re-sends kStart while heartbeats say idle (its first one lost), and
          // a repeat changes nothing. (The first scan after boot is always a keyframe; if that one is
          // lost, the unplanned-keyframe timer in on_end_of_scan sends another.)
          // A kStart while exploring comes from a server that has no keyframe of this session (it was
          // restarted, or every keyframe was lost; Server::start_unheard_agents): the next scan is a
          // keyframe, unplanned keyframes resume until one of its paths is accepted, and its paths are
          // taken although it numbers them from 1 again.
          if (cmd.command == protocol::Command::kStart && mode_ == Mode::kExploring) {
            selector_.force_next();
            path_accepted_ = false;
            follower_.forget_sequence();
            ++counters_.keyframe.starts_while_exploring;
          }
          mode_ = Mode::kExploring;
        }
        break;
      case protocol::Command::kStop:
        mode_ = Mode::kStopped;
        follower_.stop();
        break;
      case protocol::Command::kClearEmergencyStop:
        if (estop_) {
          estop_ = false;
          mode_ = Mode::kStopped;
        }
        break;
      default:
        ack.code = Status::kUnsupported;
        break;
    }
    if (ack.code == Status::kOk)
      ++f.commands_accepted;
    else
      ++f.commands_rejected;
  }
  link_.send_ack(port_, ack, now, counters_.link);
}

void Agent::handle_path(const protocol::Path& p, TimeUs now) {
  FollowerCounters& f = counters_.follower;
  protocol::Ack ack;
  ack.acked_type = protocol::MsgType::kIsoTpPhysical;
  ack.seq = static_cast<uint16_t>(p.sequence);
  ack.detail = p.sequence;
  if (p.session != cfg_.session) {
    ack.code = Status::kStale;
    ++f.paths_rejected_session;
  } else if (estop_ || mode_ != Mode::kExploring) {
    ack.code = Status::kBusy;
    ++f.paths_rejected_not_running;
  } else if (follower_.has_seq() && p.sequence == follower_.seq()) {
    // The server re-sent the path it has no acknowledgement of (ours was lost): it is the one we have,
    // so acknowledge it again and keep following without restarting.
    ack.code = Status::kOk;
    ++f.paths_duplicate;
  } else {
    path_cmd_.seq = p.sequence;
    path_cmd_.speed_limit_mps = 0.0f;
    const bool final_stop = p.waypoint_count == 0;
    // "Stop here" (count 0 with kPathFinal) becomes a one-waypoint path at the current position.
    if (final_stop && (p.flags & protocol::kPathFinal) == 0) {
      ack.code = Status::kMalformed;
    } else if (p.waypoint_count > config::kMaxPathWaypoints) {
      ack.code = Status::kNoSpace;
    } else {
      path_cmd_.count = final_stop ? 1 : p.waypoint_count;
      if (final_stop) {
        path_cmd_.waypoints[0] = Waypoint{T_A_B_.t.x, T_A_B_.t.y, 0.0f};
      } else {
        for (uint16_t i = 0; i < p.waypoint_count; ++i) {
          const protocol::Waypoint& w = p.waypoints[i];
          path_cmd_.waypoints[i] = Waypoint{w.x, w.y, static_cast<float>(w.speed_limit_mm_s) * 0.001f};
        }
      }
      ack.code = follower_.offer(path_cmd_);
    }
    if (ack.code == Status::kOk) {
      ++f.paths_accepted;
      path_accepted_ = true;
      // A detour under way: the server's new path (planned without the obstacle) gets it spliced in
      // again when it still leads past the obstacle.
      if (detour_active_ && cfg_.safety.enabled && have_odom_) {
        bool near = false;
        for (uint16_t i = 0; i < follower_.count() && !near; ++i) {
          const float dx = follower_.waypoint(i).x - detour_obstacle_.x, dy = follower_.waypoint(i).y - detour_obstacle_.y;
          near = dx * dx + dy * dy < kDetourPathNearM * kDetourPathNearM;
        }
        const Pose2f pose = planar(T_A_B_);
        const float dx = detour_w2_.x - pose.x, dy = detour_w2_.y - pose.y;
        if (!near || !splice_detour(pose, follower_.index_ahead(fmath::sqrt(dx * dx + dy * dy) + 1.0f), false))
          detour_active_ = false;
      }
    } else if (ack.code == Status::kStale) {
      ++f.paths_rejected_stale;
    } else {
      ++f.paths_rejected_malformed;
    }
  }
  link_.send_ack(port_, ack, now, counters_.link);
}

void Agent::send_heartbeat(TimeUs now) {
  protocol::Heartbeat hb;
  switch (state()) {
    case AgentState::kUninitialized: hb.state = protocol::AgentState::kBooting; break;
    case AgentState::kIdle: hb.state = protocol::AgentState::kIdle; break;
    case AgentState::kExploring: hb.state = protocol::AgentState::kExploring; break;
    case AgentState::kStopped:
    case AgentState::kWatchdogStop: hb.state = protocol::AgentState::kStopped; break;
    case AgentState::kEmergencyStop: hb.state = protocol::AgentState::kEmergencyStop; break;
  }
  hb.counter = heartbeat_counter_;
  heartbeat_counter_ = static_cast<uint8_t>((heartbeat_counter_ + 1) & 0x0F);
  hb.error_flags = error_flags(counters_, counters_at_heartbeat_);
  hb.session = cfg_.session;
  hb.uptime_ms = static_cast<uint32_t>((now - init_time_) / 1000u);
  hb.keyframes_sent = static_cast<uint8_t>(counters_.keyframe.sent);
  link_.send_heartbeat(port_, hb, now, counters_.link);
  counters_at_heartbeat_ = counters_;
}

void Agent::run_control(TimeUs now) {
  FollowerCounters& f = counters_.follower;
  ++f.control_steps;
  const TimeUs period = cfg_.scheduler.control_period_us;
  TimeUs dt_us = have_control_ ? now - last_control_ : period;
  if (dt_us > 4 * period) dt_us = 4 * period;  // after a stall, do not accelerate as if time had passed
  last_control_ = now;
  have_control_ = true;

  if (cfg_.watchdog_us != 0) {
    const bool silent = now - last_server_rx_ > cfg_.watchdog_us;
    if (silent && !watchdog_tripped_) {
      ++f.watchdog_stops;
      follower_.stop();
    }
    watchdog_tripped_ = silent;
    const bool odom_stale = !have_odom_ || now - odom_stamp_ > cfg_.watchdog_us;
    if (odom_stale && !odom_tripped_ && have_odom_) {
      ++f.odometry_timeouts;
      follower_.stop();
    }
    odom_tripped_ = odom_stale && have_odom_;
  }
  VelocityCommand cmd;
  if (!estop_ && !watchdog_tripped_ && !odom_tripped_ && mode_ == Mode::kExploring && have_odom_) {
    const bool was_active = follower_.active();
    cmd = follower_.step(planar(T_A_B_), static_cast<float>(static_cast<uint32_t>(dt_us)) * 1e-6f);
    if (was_active && follower_.completed()) ++f.paths_completed;
    if (cfg_.safety.enabled) cmd = apply_safety(cmd, now, dt_us);
  } else {
    have_safety_pose_ = false;
  }
  last_command_ = cmd;
  drive_.command(cmd.forward_mps, cmd.yaw_rate_rps);
}

// The server's word on which chunks it holds (KeyframeAck). The first one of this session switches
// re-sending on: a server that never acknowledges (before session 5) gets every chunk once, as before.
void Agent::handle_keyframe_acks() {
  KeyframeCounters& k = counters_.keyframe;
  k.acks_received += inbox_.keyframe_acks_dropped;
  k.acks_ignored += inbox_.keyframe_acks_dropped;
  for (const protocol::KeyframeAck& a : inbox_.keyframe_acks) {
    ++k.acks_received;
    if (a.session != cfg_.session) {
      ++k.acks_ignored;  // for an earlier boot: its keyframe ids mean other keyframes
      continue;
    }
    resend_.enabled = cfg_.link.chunk_resend_rounds > 0;
    if (!outbox_.acknowledge(a.keyframe_id, a.window, a.done, k)) ++k.acks_ignored;
  }
}

void Agent::run_keyframe(TimeUs now) {
  bucket_.refill(now);
  KeyframeCounters& k = counters_.keyframe;
  outbox_.expire(now, resend_, k);
  // An ISO-TP chunk is one transfer at a time; stream frames stand alone, so several go per period.
  const unsigned sends = streams_keyframes() ? cfg_.link.stream_frames_per_period : 1u;
  for (unsigned s = 0; s < sends && send_next_chunk(now); ++s) {
  }
  link_.transmit(port_, now, counters_.link);
}

bool Agent::send_next_chunk(TimeUs now) {
  KeyframeCounters& k = counters_.keyframe;
  const ChunkPick pick = streams_keyframes() || link_.chunk_slot_free() ? outbox_.pick(now, resend_) : ChunkPick{};
  if (!pick) return false;
  const size_t bytes = ServerLink::chunk_bytes(*pick.kf, pick.index);
  if (!bucket_.try_take(static_cast<uint32_t>(bytes))) {
    ++k.waits_for_tokens;
    return false;
  }
  const Result<size_t> sent = pick.kf->stream ? link_.send_keyframe_frame(port_, *pick.kf, pick.index, counters_.link)
                                              : link_.send_keyframe_chunk(*pick.kf, pick.index, now);
  if (sent.ok()) {
    k.bytes_sent += static_cast<uint32_t>(*sent);
    outbox_.chunk_sent(pick, now, k);
  } else if (sent.status() == Status::kBusy) {
    return false;  // the bus queue is full: the chunk stays due (its tokens are spent, as a lost frame's)
  } else {
    outbox_.chunk_failed(pick, k);
  }
  outbox_.expire(now, resend_, k);  // a keyframe done with its first pass leaves now if nothing is re-sent
  return true;
}

}  // namespace muitare::firmware
