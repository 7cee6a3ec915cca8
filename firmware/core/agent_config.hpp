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
  SchedulerConfig scheduler;
};

}  // namespace muitare::firmware
