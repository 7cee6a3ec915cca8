// Delivery of one agent's current path until the agent acknowledges it or a newer one supersedes it.
// A path is one ISO-TP message of up to 29 CAN FD frames: one lost frame loses it whole, and the agent's
// acknowledgement (Ack, acked_type kIsoTpPhysical, detail = the path's sequence) can be lost too. So the
// current path is re-sent when no acknowledgement came within ack_timeout_s of its last send, at most
// max_resends times; the next plan (1 s later) supersedes it anyway. Each copy carries a sequence number
// of its own (the link numbers it at sending), so "which message did the robot act on" stays one
// question with one answer; an acknowledgement of any copy of the current path answers it, one of an
// older path is stale. Pure: time is an argument.
#pragma once

#include <cstdint>
#include <optional>

#include "shared/core/status.hpp"

namespace muitare::server {

struct PathDeliveryConfig {
  double ack_timeout_s = 0.25;  // re-send when unacknowledged this long after the last send
  uint32_t max_resends = 3;     // per path; with 10 % frame loss a 14-frame path arrives 1 in 4 tries
};

struct PathDeliveryCounters {
  uint64_t acked = 0;          // paths the agent acknowledged as taken (kOk)
  uint64_t refused = 0;        // acknowledged with a refusal (not running, stale session, malformed)
  uint64_t resends = 0;        // re-sends of an unacknowledged path
  uint64_t unacknowledged = 0; // paths superseded or given up without any acknowledgement
  uint64_t stale_acks = 0;     // acks for a path older than the current one (late, duplicated)
  uint64_t duplicate_acks = 0; // a second ack for the current path
};

class PathDelivery {
 public:
  explicit PathDelivery(const PathDeliveryConfig& cfg = {}) : cfg_(cfg) {}

  // A new path replaces the current one; it is due at once.
  void on_new();
  // A copy of the current path with sequence number `seq` (increasing) was handed to ISO-TP at now_s.
  void on_sent(uint32_t seq, double now_s);
  // An acknowledgement from the agent for path `seq` with the agent's verdict.
  void on_ack(uint32_t seq, Status code);
  // True when the current path should go (again) now: new and unsent, or unacknowledged past the
  // timeout with re-sends left. Calling it when it returns true for a re-send counts the re-send.
  bool due(double now_s);

  // The sequence number of the current path's latest copy (none before the first is sent).
  std::optional<uint32_t> current() const { return has_ && sent_ ? std::optional<uint32_t>(last_seq_) : std::nullopt; }
  bool acknowledged() const { return has_ && answered_; }
  // A path (new, or a re-send due() asked for) is waiting for the transport.
  bool waiting_to_go() const { return has_ && !answered_ && (!sent_ || resend_owed_); }
  const PathDeliveryCounters& counters() const { return counters_; }

 private:
  void close_current();

  PathDeliveryConfig cfg_;
  bool has_ = false;
  uint32_t first_seq_ = 0;  // the current path's copies: first_seq_ .. last_seq_
  uint32_t last_seq_ = 0;
  bool sent_ = false;
  bool answered_ = false;
  bool resend_owed_ = false;  // due() said yes to a re-send; on_sent() clears it
  double last_sent_s_ = 0;
  uint32_t resends_ = 0;
  PathDeliveryCounters counters_;
};

}  // namespace muitare::server
