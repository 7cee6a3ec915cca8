// What the agent counts, readable by the host (tests, simulator report) and sent in part in the
// heartbeat. Counters only grow (uint32 wraps after years at these rates).
#pragma once

#include <cstdint>

namespace muitare::firmware {

// Per scan point: every input point lands in exactly one of accepted or a dropped_* reason, so
// points_in == accepted + sum(dropped_*).
struct ScanCounters {
  uint32_t chunks = 0;
  uint32_t chunks_out_of_order = 0;  // a chunk stamped earlier than the previous one: dropped whole
  uint32_t scans = 0;                // end-of-scan markers processed
  uint32_t points_in = 0;
  uint32_t accepted = 0;             // went into a voxel
  uint32_t dropped_non_finite = 0;   // NaN / inf coordinate
  uint32_t dropped_too_near = 0;     // closer than min_range_m
  uint32_t dropped_too_far = 0;      // farther than max_range_m
  uint32_t dropped_height = 0;       // z outside [min_z_m, max_z_m]
  uint32_t dropped_self_hit = 0;     // inside the robot's self box
  uint32_t dropped_out_of_order = 0; // points of out-of-order chunks
  uint32_t dropped_budget = 0;       // grid at its coarsest and still over budget
  uint32_t coarsenings = 0;          // leaf doublings done to respect the point budget
};

struct KeyframeCounters {
  uint32_t made = 0;              // scans selected as keyframes
  uint32_t skipped_no_motion = 0; // scans not selected (moved too little)
  uint32_t made_without_motion = 0; // of made: forced (kStart, or no path yet past unplanned_keyframe_us)
  uint32_t skipped_no_pose = 0;   // scans ended before any valid odometry
  uint32_t sent = 0;              // keyframes whose every chunk went out
  uint32_t dropped_stale = 0;     // unsent past max_age_us
  uint32_t dropped_queue_full = 0;// pushed out of the queue by a newer keyframe
  uint32_t chunks_sent = 0;
  uint32_t chunks_dropped = 0;    // chunks of dropped keyframes never sent
  uint32_t bytes_sent = 0;        // keyframe message bytes handed to ISO-TP
  uint32_t waits_for_tokens = 0;  // link polls that found the bucket too empty for the next chunk
  // Chunk acknowledgement and re-send (session 5, KeyframeOutbox).
  uint32_t acks_received = 0;     // KeyframeAck messages for this agent
  uint32_t acks_ignored = 0;      // of those: other session, keyframe not held, bits beyond its chunks
  uint32_t chunks_acked = 0;      // chunks the server said it has (each counted once)
  uint32_t chunks_resent = 0;     // chunks sent again because unacknowledged after the ack timeout
  uint32_t keyframes_acked = 0;   // keyframes the server acknowledged whole
  uint32_t keyframes_given_up = 0;// sent once but left with chunks unacknowledged (superseded, rounds or age spent)
  uint32_t starts_while_exploring = 0; // kStart from a server with no keyframe of ours: a keyframe now
};

struct FollowerCounters {
  uint32_t paths_accepted = 0;
  uint32_t paths_rejected_malformed = 0;  // undecodable, bad CRC, bad counts, non-finite, out of bounds
  uint32_t paths_rejected_stale = 0;      // sequence number not newer than the current one
  uint32_t paths_rejected_not_running = 0;// arrived while idle, stopped or e-stopped (not followed)
  uint32_t paths_rejected_session = 0;    // planned for another session (before a reboot)
  uint32_t paths_duplicate = 0;           // the current path again (a re-send): acknowledged, not restarted
  uint32_t paths_completed = 0;           // reached the last waypoint
  uint32_t commands_accepted = 0;         // control commands acted upon
  uint32_t commands_rejected = 0;         // for another session, or unknown
  uint32_t watchdog_stops = 0;            // server silent past the watchdog
  uint32_t emergency_stops = 0;           // e-stop messages or local e-stop calls
  uint32_t odometry_rejected = 0;         // non-finite, non-unit quaternion, absurd position, time backwards
  uint32_t odometry_timeouts = 0;         // stopped because odometry went silent past the watchdog
  uint32_t control_steps = 0;
};

struct LinkCounters {
  uint32_t frames_rx = 0;
  uint32_t frames_rx_ignored = 0;   // not for this node or unknown type
  uint32_t frames_rx_malformed = 0;
  uint32_t frames_tx = 0;
  uint32_t tx_failures = 0;         // the port refused a frame (no space / error)
  uint32_t heartbeats_sent = 0;
  uint32_t poses_sent = 0;          // OdometryPose messages
  uint32_t isotp_errors = 0;        // ISO-TP aborts (timeouts, wrong sequence, overflow)
};

// The safety layer (firmware/core/safety/): obstacle stops, stalls, back-offs, blocked paths.
struct SafetyCounters {
  uint32_t scans = 0;               // scans whose obstacles were taken
  uint32_t obstacle_points = 0;     // points added (summed over scans)
  uint32_t points_dropped_full = 0; // obstacle points of a scan beyond kMaxObstaclePoints (not kept)
  uint32_t slowdowns = 0;           // control steps whose speed the corridor lowered
  uint32_t stops = 0;               // onsets of an obstacle stop (the corridor held a robot that wanted to go)
  uint32_t completed_short = 0;     // paths ended as reached, held within 0.5 m of their end (of paths_completed)
  uint32_t stalls = 0;              // onsets of a drive stall (commanded, not moving; or the drive said so)
  uint32_t detours = 0;             // ways round an obstacle spliced into the path (DetourPlan)
  uint32_t backoffs = 0;            // back-off manoeuvres started
  uint32_t backoffs_rear_blocked = 0; // ... cut short because the rear corridor was not free
  uint32_t paths_blocked = 0;       // paths dropped and reported blocked (PathEvent) after max_backoffs
  uint32_t blocked_reports_failed = 0; // PathEvent frames the port refused
};

struct AgentCounters {
  ScanCounters scan;
  KeyframeCounters keyframe;
  FollowerCounters follower;
  LinkCounters link;
  SafetyCounters safety;
};

}  // namespace muitare::firmware
