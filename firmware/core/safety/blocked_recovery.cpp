#include "firmware/core/safety/blocked_recovery.hpp"

namespace muitare::firmware {

const char* to_string(RecoveryPhase p) {
  switch (p) {
    case RecoveryPhase::kFollowing: return "following";
    case RecoveryPhase::kHeld: return "held";
    case RecoveryPhase::kBackingOff: return "backing-off";
    case RecoveryPhase::kWaiting: return "waiting";
  }
  return "unknown";
}

void BlockedRecovery::configure(const SafetyConfig& cfg, uint32_t seed) {
  cfg_ = cfg;
  // xorshift32 needs a nonzero state; mix the seed so neighbouring node ids differ from the first draw.
  uint32_t x = seed * 2654435761u + 0x9E3779B9u;
  rng_ = x != 0 ? x : 1u;
  phase_ = RecoveryPhase::kFollowing;
  since_ = until_ = 0;
  backed_m_ = progress_m_ = 0.0f;
  attempts_ = 0;
}

uint32_t BlockedRecovery::next_random() {
  rng_ ^= rng_ << 13;
  rng_ ^= rng_ >> 17;
  rng_ ^= rng_ << 5;
  return rng_;
}

TimeUs BlockedRecovery::jitter(TimeUs span) {
  if (span == 0) return 0;
  return static_cast<TimeUs>((static_cast<uint64_t>(next_random()) * span) >> 32);
}

RecoveryOutput BlockedRecovery::begin_backoff(const RecoveryInput& in, SafetyCounters& c) {
  RecoveryOutput out;
  out.override = true;
  if (progress_m_ >= cfg_.progress_reset_m) attempts_ = 0;
  progress_m_ = 0.0f;
  ++attempts_;
  if (attempts_ > cfg_.max_backoffs) {
    // Tried often enough: give the path back to the planner (and start afresh on the next one), but
    // still back off, so a robot that gives up is not left touching what stopped it.
    attempts_ = 0;
    out.report_blocked = true;
  }
  ++c.backoffs;
  phase_ = RecoveryPhase::kBackingOff;
  since_ = in.now;
  backed_m_ = 0.0f;
  return out;
}

RecoveryOutput BlockedRecovery::step(const RecoveryInput& in, SafetyCounters& c) {
  RecoveryOutput out;
  switch (phase_) {
    case RecoveryPhase::kFollowing:
      if (!in.following) return out;
      if (in.stalled) return begin_backoff(in, c);
      if (in.held) {
        ++c.stops;
        phase_ = RecoveryPhase::kHeld;
        since_ = in.now;
        until_ = in.now + cfg_.blocked_wait_us + jitter(cfg_.jitter_us / 4);
        return out;
      }
      progress_m_ += in.moved_m;
      return out;
    case RecoveryPhase::kHeld:
      if (!in.following || (!in.held && !in.stalled)) {
        phase_ = RecoveryPhase::kFollowing;  // the way cleared (a teammate passed) or the path is gone
        return out;
      }
      if (in.stalled || in.now >= until_) return begin_backoff(in, c);
      return out;  // the follower's command is already capped to zero
    case RecoveryPhase::kBackingOff: {
      out.override = true;
      backed_m_ += in.moved_m;
      const bool rear_free = in.behind_m > cfg_.stop_gap_m;
      if (backed_m_ >= cfg_.backoff_m || !rear_free || in.now - since_ >= cfg_.backoff_timeout_us) {
        if (!rear_free && backed_m_ < cfg_.backoff_m) ++c.backoffs_rear_blocked;
        phase_ = RecoveryPhase::kWaiting;
        since_ = in.now;
        until_ = in.now + cfg_.resume_delay_us + jitter(cfg_.jitter_us);
        return out;  // forward_mps 0: stop now
      }
      out.forward_mps = -cfg_.backoff_mps;
      return out;
    }
    case RecoveryPhase::kWaiting:
      if (in.now >= until_) {
        phase_ = RecoveryPhase::kFollowing;
        return out;
      }
      out.override = true;
      return out;
  }
  return out;
}

}  // namespace muitare::firmware
