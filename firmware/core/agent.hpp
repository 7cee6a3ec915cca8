// The agent firmware core: one object per robot owning all of its buffers (no heap, no globals), so
// the simulator can run one instance per robot in one process and the MCU one static instance.
//
// Data flow (frames: S sensor, B base, A agent odometry frame A_i):
//   on_scan_chunk(points in S) ─► VoxelDownsampler (crop, self-hit, voxel centroids, point budget)
//   on_end_of_scan ─► KeyframeSelector (distance / rotation since the last keyframe, pose T_A_B from
//                     on_odometry) ─► quantize (int16 cm) ─► KeyframeOutbox (bounded, stale dropping, kept until
//                     the server acknowledges every chunk: missing ones re-sent, bounded)
//   keyframe task ─► TokenBucket (bandwidth budget) ─► ServerLink: keyframe chunks over ISO-TP to node 0
//   link task     ◄─ ServerLink: paths (ISO-TP), control commands (e-stop / release), server liveness;
//                 ─► heartbeat and OdometryPose at fixed rates
//   control task  ─► PathFollower (pure pursuit, speed capped by the safety layer) ─► BlockedRecovery
//                     (back-off / wait overrides; blocked paths dropped and reported as PathEvent)
//                     ─► Drive::command(v, w); zero on watchdog / e-stop / no path / stale odometry
//   safety task   ─► ObstacleMemory (lidar obstacles from each scan's voxels, at end of scan) ─► corridor
//                     clearance along the follower's arc ─► the follower's speed cap for the next step
//
// Time is injected: every input carries its TimeUs and step(now) runs the scheduler's due tasks
// (control 50 Hz, link 500 Hz, keyframe 100 Hz by default). Nothing blocks, nothing allocates after
// init(); bad input is counted (counters()) and never acted upon.
//
// Typical use (simulation, one instance per robot):
//   static Agent agent(port, drive, &ticks);   // or a member; the object is ~40 KiB
//   AgentConfig cfg; cfg.node_id = 1; cfg.T_base_sensor = ...;
//   if (agent.init(cfg, now) != Status::kOk) ...
//   loop: agent.on_odometry(T_A_B, t); agent.on_scan_chunk(pts, n, t); ... agent.on_end_of_scan(t);
//         agent.step(now);
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/config.hpp"
#include "firmware/core/agent_config.hpp"
#include "firmware/core/agent_counters.hpp"
#include "firmware/core/follow/path_follower.hpp"
#include "firmware/core/keyframe/keyframe_outbox.hpp"
#include "firmware/core/keyframe/keyframe_selector.hpp"
#include "firmware/core/link/server_link.hpp"
#include "firmware/core/link/token_bucket.hpp"
#include "firmware/core/ports.hpp"
#include "firmware/core/safety/blocked_recovery.hpp"
#include "firmware/core/safety/corridor.hpp"
#include "firmware/core/safety/detour.hpp"
#include "firmware/core/safety/obstacle_memory.hpp"
#include "firmware/core/safety/stall_detector.hpp"
#include "firmware/core/scan/voxel_downsampler.hpp"
#include "firmware/core/sched/scheduler.hpp"
#include "shared/can/can_port.hpp"
#include "shared/core/geometry.hpp"
#include "shared/core/status.hpp"

namespace muitare::firmware {

enum class AgentState : uint8_t {
  kUninitialized = 0,
  kIdle = 1,           // waiting for the server's kStart (skipped with AgentConfig::auto_start)
  kExploring = 2,      // following paths as they come (stopped while it has none)
  kStopped = 3,        // kStop received (or e-stop released): holding still, paths refused
  kWatchdogStop = 4,   // server silent or odometry stale past the watchdog: stopped until both return
  kEmergencyStop = 5,  // latched until kClearEmergencyStop
};
const char* to_string(AgentState s);

// Indices into task_stats().
enum class TaskId : uint8_t { kLink = 0, kControl = 1, kKeyframe = 2, kSafety = 3 };

class Agent {
 public:
  // The ports must outlive the agent. `ticks` (optional) measures task execution time.
  Agent(can::Port& server_port, Drive& drive, TickSource* ticks = nullptr);
  Agent(const Agent&) = delete;
  Agent& operator=(const Agent&) = delete;

  // Validates the configuration (kInvalidArgument names no field: check the ranges in
  // agent_config.hpp) and resets every buffer, counter and the scheduler, with tasks phased at `now`.
  Status init(const AgentConfig& cfg, TimeUs now);

  // --- Inputs (callable any time between steps; cheap, no I/O) ---
  // A chunk of one scan, sensor frame S. Chunks stamped before the previous chunk are dropped whole.
  void on_scan_chunk(const LidarPoint* points, size_t n, TimeUs stamp);
  // The scan is complete: selects, quantizes and queues a keyframe if the base moved enough.
  void on_end_of_scan(TimeUs stamp);
  // Base pose in the agent frame A_i (T_A_B). Implausible poses and time going backwards are rejected.
  void on_odometry(const Pose3f& T_A_B, TimeUs stamp);
  // Feeds every chunk the source has ready (at most max_chunks); returns how many were taken.
  size_t pump(LidarSource& source, size_t max_chunks = 16) {
    size_t n = 0;
    ScanChunk c;
    while (n < max_chunks && source.next_chunk(c)) {
      ++n;
      if (c.count > 0) on_scan_chunk(c.points, c.count, c.stamp_us);
      if (c.end_of_scan) on_end_of_scan(c.stamp_us);
    }
    return n;
  }
  // The drive reports a stall itself (CAN drive: WheelOdometry kWheelStalled or DriveStatus
  // kFaultMotorStall): ORed with the agent's own commanded-vs-measured check until the next call.
  void on_drive_stall(bool stalled) { drive_stalled_ = stalled; }
  // Local emergency stop (a button, a bumper): latched like the CAN e-stop, released by the server.
  void emergency_stop();

  // Runs the due tasks: link (CAN in/out), control (drive command), keyframe (send within budget).
  // Call it at least every link period (2 ms by default); calling less often is safe but skips
  // periods (TaskStats::late counts them) and slows ISO-TP transfers.
  void step(TimeUs now);
  // When step() next has something to do: a lock-step simulator can advance its clock to it.
  TimeUs next_due() const { return scheduler_.next_due(); }

  // --- Read-outs ---
  AgentState state() const;
  const AgentCounters& counters() const { return counters_; }
  const TaskStats& task_stats(TaskId id) const { return scheduler_.stats(static_cast<size_t>(id)); }
  const TaskStats& ingest_stats() const { return ingest_stats_; }  // on_scan_chunk + on_end_of_scan
  const VelocityCommand& last_command() const { return last_command_; }
  // The last (or current) scan's voxel grid: centroids in S, the leaf it ended at.
  const VoxelDownsampler& downsampler() const { return downsampler_; }
  const PathFollower& follower() const { return follower_; }
  const ObstacleMemory& obstacles() const { return obstacles_; }
  const Clearance& clearance() const { return clearance_; }
  RecoveryPhase recovery_phase() const { return recovery_.phase(); }
  size_t keyframes_queued() const { return outbox_.size(); }
  const AgentConfig& config() const { return cfg_; }

 private:
  static void link_task(void* self, TimeUs now);
  static void control_task(void* self, TimeUs now);
  static void keyframe_task(void* self, TimeUs now);
  static void safety_task(void* self, TimeUs now);
  void run_safety(TimeUs now);
  VelocityCommand apply_safety(const VelocityCommand& cmd, TimeUs now, TimeUs dt_us);
  bool try_detour(const Pose2f& pose, TimeUs now);
  bool splice_detour(const Pose2f& pose, uint16_t rejoin_index, bool with_w1);
  void run_link(TimeUs now);
  void run_control(TimeUs now);
  void run_keyframe(TimeUs now);
  bool send_next_chunk(TimeUs now);  // false: nothing (more) to send this period
  // Keyframes go as stream frames (LinkConfig::keyframe_stream, CAN FD only), else as ISO-TP chunks.
  bool streams_keyframes() const { return cfg_.link.keyframe_stream && cfg_.link.can_fd; }
  void handle_command(const protocol::ControlCommand& cmd, TimeUs now);
  void handle_path(const protocol::Path& path, TimeUs now);
  void handle_keyframe_acks();
  void send_heartbeat(TimeUs now);
  enum class Mode : uint8_t { kIdle, kExploring, kStopped };

  can::Port& port_;
  Drive& drive_;
  TickSource* ticks_;
  AgentConfig cfg_{};
  bool initialized_ = false;

  // Scan ingest.
  bool scan_open_ = false;
  TimeUs last_chunk_stamp_ = 0;
  bool have_chunk_stamp_ = false;
  // Odometry.
  Pose3f T_A_B_{};
  TimeUs odom_stamp_ = 0;
  bool have_odom_ = false;
  // Safety.
  TimeUs last_server_rx_ = 0;
  bool watchdog_tripped_ = false;
  bool odom_tripped_ = false;
  bool estop_ = false;
  Mode mode_ = Mode::kIdle;
  TimeUs init_time_ = 0;
  TimeUs next_heartbeat_ = 0;
  TimeUs next_pose_ = 0;
  uint8_t heartbeat_counter_ = 0;
  AgentCounters counters_at_heartbeat_{};
  LinkInbox inbox_;
  PathCommand path_cmd_;
  TimeUs last_control_ = 0;
  bool have_control_ = false;
  VelocityCommand last_command_{};
  uint32_t next_keyframe_id_ = 0;
  bool path_accepted_ = false;        // a path of this session was accepted (the server has our map)
  bool have_keyframe_stamp_ = false;
  TimeUs last_keyframe_stamp_ = 0;    // scan stamp of the last keyframe made

  AgentCounters counters_{};
  TaskStats ingest_stats_{};
  Scheduler scheduler_;
  VoxelDownsampler downsampler_;
  KeyframeSelector selector_;
  KeyframeOutbox outbox_;
  ResendPolicy resend_;  // enabled by the first KeyframeAck of this session
  TokenBucket bucket_;
  PathFollower follower_;
  ServerLink link_;
  // Safety layer.
  ObstacleMemory obstacles_;
  Clearance clearance_{};
  StallDetector stall_;
  BlockedRecovery recovery_;
  bool drive_stalled_ = false;
  bool was_stalled_ = false;
  bool was_capped_ = false;
  bool have_safety_pose_ = false;
  Pose2f safety_pose_{};      // pose at the previous control step (measured speed, distance moved)
  uint8_t path_reasons_ = 0;  // PathEventReason bits seen on the current path
  // A detour round an obstacle (DetourPlan), kept across the server's new paths until passed.
  bool detour_active_ = false;
  RecoveryPhase last_phase_ = RecoveryPhase::kFollowing;
  Waypoint detour_w1_{}, detour_w2_{};
  ObstaclePoint detour_obstacle_{};
  TimeUs detour_until_ = 0;
};

}  // namespace muitare::firmware
