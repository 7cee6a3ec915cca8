// What a robot does when it cannot go on (a pure state machine: one step per control period, time and
// measurements in, an override of the follower's command out).
//
//   following ──(the corridor holds the robot)──► held ──(held blocked_wait + jitter/4)──► backing off
//       ▲                                          │ (obstacle gone)                          │
//       └───────────────────────────────────────────┘                                          ▼
//       └──────────────(resume_delay + jitter)─────── waiting ◄──(backoff_m driven, rear blocked, timeout)
//   following/held ──(stall: commanded, not moving)──► backing off
//
// Every back-off counts an attempt; the back-off after max_backoffs of them without progress_reset_m of
// progress in between comes with report_blocked (the agent drops the path and tells the server) and is
// still made, so a robot that gives up is not left touching what stopped it. The
// jitter is drawn from a generator seeded per node and session, so two robots that met head-on do not
// back off and return in step for ever.
#pragma once

#include <cstdint>

#include "firmware/core/agent_config.hpp"
#include "firmware/core/safety/obstacle_memory.hpp"
#include "shared/core/geometry.hpp"

namespace muitare::firmware {

enum class RecoveryPhase : uint8_t { kFollowing = 0, kHeld = 1, kBackingOff = 2, kWaiting = 3 };
const char* to_string(RecoveryPhase p);

struct RecoveryInput {
  TimeUs now = 0;
  bool following = false;      // a path is active (the follower has somewhere to go)
  bool held = false;           // the corridor stops a robot that wants to go forward
  bool stalled = false;        // the drive does not move although commanded (StallDetector, or the drive says so)
  float moved_m = 0;           // odometry distance since the previous step
  float behind_m = 0;          // rear clearance (Clearance::behind_m)
};

struct RecoveryOutput {
  bool override = false;       // true: drive forward_mps (and no yaw) instead of the follower's command
  float forward_mps = 0;
  bool report_blocked = false; // this step: drop the path, report it blocked
};

class BlockedRecovery {
 public:
  void configure(const SafetyConfig& cfg, uint32_t seed);
  RecoveryOutput step(const RecoveryInput& in, SafetyCounters& c);
  RecoveryPhase phase() const { return phase_; }
  uint8_t backoffs_without_progress() const { return attempts_; }

 private:
  uint32_t next_random();
  TimeUs jitter(TimeUs span);
  RecoveryOutput begin_backoff(const RecoveryInput& in, SafetyCounters& c);

  SafetyConfig cfg_{};
  uint32_t rng_ = 1;
  RecoveryPhase phase_ = RecoveryPhase::kFollowing;
  TimeUs since_ = 0;       // phase start
  TimeUs until_ = 0;       // held: back off at; waiting: resume at
  float backed_m_ = 0;     // reversed so far in this back-off
  float progress_m_ = 0;   // driven while following since the last back-off
  uint8_t attempts_ = 0;   // back-offs since progress_reset_m of progress
};

}  // namespace muitare::firmware
