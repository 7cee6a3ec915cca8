// Run-time parameters of one agent, with every default in one struct (as KISS-ICP keeps its config).
// Capacities are compile-time (firmware/config.hpp); these are the tunables within them.
// Frames: S = lidar sensor frame, B = robot base frame, A = the agent's odometry frame A_i.
#pragma once

#include <cstdint>

#include "firmware/config.hpp"
#include "shared/core/geometry.hpp"

namespace muitare::firmware {

struct ScanFilterConfig {
  float min_range_m = 0.5f;    // closer returns are dropped (too_near)
  float max_range_m = 60.0f;   // farther returns are dropped (too_far); must be < 1000 x leaf_size_m
  float min_z_m = -3.0f;       // sensor-frame height crop (ground / ceiling); outside: dropped (height)
  float max_z_m = 3.0f;
  // Self-hit box in the sensor frame: returns off the robot's own body (mast, chassis) are dropped.
  Vec3f self_box_min{-0.6f, -0.4f, -1.0f};
  Vec3f self_box_max{0.3f, 0.4f, 0.2f};
  float leaf_size_m = 0.2f;    // base voxel edge; doubled while a scan has more voxels than the budget
  uint16_t point_budget = config::kMaxKeyframePoints;  // <= kMaxKeyframePoints
};

struct KeyframeConfig {
  float min_distance_m = 1.0f;     // a new keyframe once the base moved this far since the last one,
  float min_rotation_rad = 0.35f;  // or turned this much (about 20 degrees)
  TimeUs max_age_us = 2'000'000;   // a keyframe still unsent after this long is dropped as stale
  // Until the first path of this session is accepted, a keyframe at least this often even without
  // motion (0 = never): the server plans only for agents it has a keyframe of, and an agent without a
  // plan never moves, so a lost first keyframe (the first scan after boot always is one) would
  // otherwise leave it idle for good. Once a path was accepted the server evidently has its map.
  TimeUs unplanned_keyframe_us = 2'000'000;
};

struct LinkConfig {
  uint32_t bandwidth_bytes_per_s = 20'000;  // token-bucket rate for keyframe payload bytes
  uint32_t burst_bytes = 4'000;             // bucket depth
  TimeUs heartbeat_period_us = 500'000;     // 2 Hz heartbeat
  TimeUs pose_period_us = 100'000;          // 10 Hz OdometryPose to the server (0 = never)
  bool can_fd = true;                       // CAN FD frames (64 B) or classic (8 B)
  // ISO-TP N_Bs (wait for the server's flow control). The ISO default of 1 s stalls the keyframe
  // stream for a second per lost flow-control frame (or lost first frame); the server answers within
  // a poll (a few ms; a HIL server's planning step rarely takes 100 ms). Since chunks are re-sent
  // (session 5), a wait that gives up too early costs a re-send, and a long one costs the stream's
  // time: at 10 % loss 19 % of chunks lose their first frame or flow control (docs/faults.md: 250 ms
  // delivered 29 % of the points in 30 s, 100 ms 47 %).
  uint32_t isotp_n_bs_us = 100'000;
  // Points per keyframe chunk (4..config::kPointsPerChunk: at most 256 chunks per keyframe). Each
  // chunk is one ISO-TP message, lost whole with any one of its frames: at 10 % frame loss a 160-point
  // chunk (16 frames + flow control) arrives 17 % of the time, a 40-point one (5 + 1) 53 %. But every
  // chunk waits for one flow-control round trip, so 26 small chunks per keyframe instead of 7 slow
  // the stream (keyframes pushed out of the queue, partial keyframes, fewer merges: docs/faults.md).
  uint16_t points_per_chunk = config::kPointsPerChunk;
  // Keyframes as single CAN FD frames (shared/protocol/keyframe_stream.hpp: a head frame and data
  // frames of 9 points, each acknowledged and re-sent on its own) instead of ISO-TP chunks of
  // points_per_chunk points. CAN FD only: on classic CAN the ISO-TP chunks are used whatever this says.
  // Needs a server that reads the stream (this project's, since session 9).
  bool keyframe_stream = false;
  // Stream frames handed to the bus per keyframe period at most (the token bucket still paces them).
  uint8_t stream_frames_per_period = 8;
  // Chunk re-send (docs/faults.md), active once the server acknowledges chunks (KeyframeAck): a round
  // re-sends every unacknowledged chunk of a keyframe this long after its last chunk went out (the
  // server acknowledges within its step), at most chunk_resend_rounds rounds per keyframe (0 = never),
  // and never past KeyframeConfig::max_age_us after the scan.
  TimeUs chunk_ack_timeout_us = 100'000;
  uint8_t chunk_resend_rounds = 6;
};

struct FollowerConfig {
  float max_speed_mps = 1.5f;         // clamped to config::kTopSpeedMps
  float max_accel_mps2 = 1.0f;
  float max_decel_mps2 = 1.5f;
  float max_yaw_rate_rps = 1.2f;
  float max_lateral_accel_mps2 = 1.0f;  // slows for sharp turns: v^2 * curvature <= this
  float lookahead_min_m = 0.6f;
  float lookahead_max_m = 2.5f;
  float lookahead_time_s = 0.8f;        // lookahead = clamp(v * this, min, max)
  float goal_tolerance_m = 0.2f;        // path done within this distance of the last waypoint
  float turn_in_place_rad = 1.0f;       // heading error above this: stop and turn first
  float max_waypoint_coord_m = 5000.0f; // paths with coordinates beyond this are malformed
  float max_waypoint_gap_m = 50.0f;     // and with waypoints farther apart than this
};

// The on-board safety layer (firmware/core/safety/, docs/firmware.md "Safety layer"): lidar obstacles
// in the corridor the robot is about to sweep slow and stop it whatever the server's path says; a robot
// held by an obstacle or stalled (commanded but not moving) backs off, waits a seeded random time and
// resumes; after repeated failures it drops the path and reports it blocked (PathEvent). Geometry in
// the base frame B (x forward, y left, z up); defaults fit the simulator's 0.9 x 0.6 m robot.
struct SafetyConfig {
  // Off by default (session 6): with it on, a robot no longer pushes a teammate parked on its path out of
  // the way, and the server still plans through parked teammates, so one oracle case (loop, 2 agents,
  // mtare) no longer completes; muitare-sim run --safety on turns it on (docs/firmware.md has the figures).
  bool enabled = false;             // false: the follower's command goes to the drive unchanged
  // Obstacle points: voxel centroids of each scan within window_m of the base whose height above the
  // ground plane under the robot lies in the band [min_height_m + slope x (d - front_m), max_height_m]
  // (d = horizontal distance from the base). The band's floor rises with distance so a ramp or a terrain
  // bump ahead (the garage's 9.5 degree ramps, campus bumps up to ~10 degrees) is not an obstacle.
  float base_height_m = 0.27f;      // base origin above the ground it stands on (simulator: 0.27)
  float min_height_m = 0.10f;       // lower points are floor (rough ground, noise)
  float max_height_m = 1.2f;        // higher points are overhangs the robot passes under (planner's clearance)
  float ground_slope = 0.2f;        // tan of the slope change allowed ahead (11 degrees)
  float window_m = 3.5f;            // obstacle points farther than this from the base are not kept
  // A scan cannot see low obstacles near the robot (a VLP-16 at 0.72 m sees a 0.45 m high teammate
  // only beyond ~1 m): points remembered from earlier scans are kept while nearer than blind_radius_m
  // (and not older than hold_us); farther ones are forgotten when the next scan sees that ring again.
  float blind_radius_m = 1.3f;
  TimeUs hold_us = 4'000'000;
  // Corridor: the robot's footprint swept along the arc of the follower's curvature.
  float half_width_m = 0.30f;       // robot half width
  float side_margin_m = 0.10f;      // corridor half width = half_width_m + side_margin_m
  float front_m = 0.45f;            // base origin to the front bumper
  float rear_m = 0.45f;             // base origin to the rear bumper
  float stop_gap_m = 0.25f;         // stop this far before an obstacle (bumper to obstacle)
  float reaction_s = 0.2f;          // scan age + control latency, driven at the current speed
  float look_m = 3.0f;              // corridor length ahead of the bumper that is evaluated
  // Back-off (BlockedRecovery).
  TimeUs blocked_wait_us = 1'500'000;  // held by an obstacle this long (plus jitter): back off
  float stall_min_mps = 0.15f;         // stall: commanded at least this (filtered) ...
  float stall_ratio = 0.3f;            // ... and measured below this share of it ...
  TimeUs stall_time_us = 500'000;      // ... for this long
  float backoff_m = 0.5f;              // reverse this far (odometry), if the rear corridor is free
  float backoff_mps = 0.3f;
  TimeUs backoff_timeout_us = 3'000'000;
  TimeUs resume_delay_us = 1'000'000;  // then wait this long plus a seeded random share of jitter
  TimeUs jitter_us = 2'000'000;        // (per node and session, so two robots do not mirror each other)
  uint8_t max_backoffs = 3;            // back-offs without progress before the path is reported blocked
  float progress_reset_m = 2.0f;       // driven this far along paths since the last back-off: count reset
};

struct SchedulerConfig {
  TimeUs control_period_us = 20'000;   // 50 Hz trajectory follower
  TimeUs link_period_us = 2'000;       // CAN receive / ISO-TP progress / heartbeat
  TimeUs keyframe_period_us = 10'000;  // keyframe selection, quantization, queueing
  // Budgets for the overrun counters, in ticks of the injected TickSource (ns on Linux,
  // instructions / 40 on the MCU under QEMU). 0 = no overrun accounting.
  uint32_t control_budget_ticks = 0;
  uint32_t link_budget_ticks = 0;
  uint32_t keyframe_budget_ticks = 0;
};

struct AgentConfig {
  uint8_t node_id = 1;    // CAN node, 1..protocol::kMaxAgents (0 is the server)
  uint16_t session = 1;   // boot id, nonzero, new at every boot: a new session means a new origin A_i
  bool auto_start = false; // follow paths without waiting for the server's kStart command
  Pose3f T_base_sensor;   // fixed lidar mount: sensor frame S into base frame B
  // Stop when nothing addressed to this agent (or broadcast) came from the server for this long, or
  // when odometry is older than this. 0 disables both (tests, bench); the server must then talk at
  // least this often (paths, control commands, acks, ISO-TP flow control all count).
  TimeUs watchdog_us = 1'000'000;
  ScanFilterConfig scan;
  KeyframeConfig keyframe;
  LinkConfig link;
  FollowerConfig follower;
  SafetyConfig safety;
  SchedulerConfig scheduler;
};

}  // namespace muitare::firmware
