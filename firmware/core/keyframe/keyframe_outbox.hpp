// The bounded queue of keyframes waiting for bandwidth, and for the server's acknowledgement.
//
// A keyframe goes out chunk by chunk (one ISO-TP message each), oldest keyframe first: the first pass.
// Any one lost CAN frame loses its chunk, so once the server acknowledges chunks (KeyframeAck, session
// 5) a keyframe stays here after its first pass until the server has every chunk, and the missing
// ones are sent again (docs/faults.md: idempotent, repeated until acknowledged or superseded, bounded):
//   - a re-send round starts ack_timeout_us after the keyframe's last chunk went out and sends each
//     chunk not yet acknowledged once; at most resend_rounds rounds per keyframe;
//   - first-pass chunks always go before re-sends, and among keyframes with re-sends due the newest
//     goes first (fresh data is worth more than old);
//   - a keyframe is given up when a new one needs its slot (superseded), when its rounds are spent,
//     or max_age_us after its scan (the server delivers what it has after its own wait).
// Without a KeyframeAck this session (a server that does not acknowledge chunks) nothing is
// re-sent and a keyframe leaves the queue when its first pass is done, as before session 5.
//
// A new keyframe pushes out the oldest one when the queue is full, and a keyframe still unsent
// max_age_us after its scan is dropped as stale: under a starved link the agent sends fresh data late
// rather than old data forever. Every drop is counted (keyframes and the chunks that never went out).
#pragma once

#include <cstddef>

#include "firmware/config.hpp"
#include "firmware/core/agent_counters.hpp"
#include "firmware/core/keyframe/keyframe_record.hpp"

namespace muitare::firmware {

struct ResendPolicy {
  bool enabled = false;          // the server acknowledges chunks (a KeyframeAck came this session)
  TimeUs ack_timeout_us = 100'000;
  uint8_t rounds = 3;            // re-send rounds per keyframe (0 = never)
};

// The chunk to send next: which keyframe, which chunk, and whether it is a re-send.
struct ChunkPick {
  KeyframeRecord* kf = nullptr;
  uint16_t index = 0;
  bool resend = false;
  explicit operator bool() const { return kf != nullptr; }
};

class KeyframeOutbox {
 public:
  void configure(TimeUs max_age_us) {
    max_age_us_ = max_age_us;
    size_ = 0;
    for (size_t i = 0; i < config::kKeyframeQueue; ++i) order_[i] = static_cast<uint8_t>(i);
  }

  // A slot for the next keyframe, filled in place (no 6 KiB copy); push() makes it visible.
  // When the queue is full the oldest keyframe is dropped now.
  KeyframeRecord& reserve(KeyframeCounters& c) {
    if (size_ == config::kKeyframeQueue) drop_at(0, c, Drop::kSuperseded);
    KeyframeRecord& r = slots_[order_[size_]];
    r.reset_send_state();
    return r;
  }
  void push() { ++size_; }

  // Drops keyframes past max_age_us and those with nothing left to do under `policy` (all acknowledged,
  // or first pass done and no re-send possible any more).
  void expire(TimeUs now, const ResendPolicy& policy, KeyframeCounters& c) {
    for (size_t i = 0; i < size_;) {
      KeyframeRecord& r = at(i);
      if (now > r.stamp_us && now - r.stamp_us > max_age_us_) {
        drop_at(i, c, Drop::kStale);
      } else if (r.first_pass_done() && (r.all_done() || !policy.enabled || r.resend_rounds >= policy.rounds)) {
        if (r.all_done()) {
          if (policy.enabled) ++c.keyframes_acked;
        } else if (policy.enabled) {
          ++c.keyframes_given_up;
        }
        remove_at(i);
      } else {
        ++i;
      }
    }
  }

  // The chunk that should go next, or none: the oldest keyframe's next first-pass chunk, else the
  // first missing chunk of the newest keyframe whose re-send round is open or due.
  ChunkPick pick(TimeUs now, const ResendPolicy& policy) {
    for (size_t i = 0; i < size_; ++i) {
      KeyframeRecord& r = at(i);
      if (!r.first_pass_done()) return ChunkPick{&r, r.next_chunk, false};
    }
    if (!policy.enabled) return {};
    for (size_t i = size_; i-- > 0;) {
      KeyframeRecord& r = at(i);
      if (r.all_done()) continue;
      if (!r.round_open) {
        if (r.resend_rounds >= policy.rounds || now < r.last_sent_us + policy.ack_timeout_us) continue;
        r.round_open = true;
        r.resend_cursor = 0;
      }
      while (r.resend_cursor < r.chunk_count() && r.chunk_done(r.resend_cursor)) ++r.resend_cursor;
      if (r.resend_cursor < r.chunk_count()) return ChunkPick{&r, r.resend_cursor, true};
      close_round(r);  // everything left in this round was acknowledged meanwhile
    }
    return {};
  }

  // The picked chunk was handed to the transport.
  void chunk_sent(const ChunkPick& p, TimeUs now, KeyframeCounters& c) {
    KeyframeRecord& r = *p.kf;
    r.last_sent_us = now;
    if (p.resend) {
      ++c.chunks_resent;
      advance_round(r);
      return;
    }
    ++r.next_chunk;
    ++c.chunks_sent;
    if (r.first_pass_done()) ++c.sent;
  }

  // The picked chunk could not be encoded or handed over: skip it (counted as dropped; a re-send
  // round moves on too, so a chunk that cannot be encoded never loops).
  void chunk_failed(const ChunkPick& p, KeyframeCounters& c) {
    KeyframeRecord& r = *p.kf;
    ++c.chunks_dropped;
    if (p.resend) {
      advance_round(r);
      return;
    }
    ++r.next_chunk;
  }

  // The server needs the chunks set in `done` (window w: chunks 8w..8w+7) of keyframe `id` no more.
  // Bits beyond the keyframe's last chunk are ignored (the server says 0xFF for a keyframe it already
  // delivered). Returns false, changing nothing, when the keyframe is not held here, or the bits name
  // no chunk of it, or one that has not gone out yet (it cannot have arrived): a stale, duplicated or
  // hostile acknowledgement changes nothing it should not.
  bool acknowledge(uint32_t id, uint8_t window, uint8_t done, KeyframeCounters& c) {
    for (size_t i = 0; i < size_; ++i) {
      KeyframeRecord& r = at(i);
      if (r.id != id) continue;
      const unsigned first = static_cast<unsigned>(window) * 8u;
      const unsigned count = r.chunk_count();
      uint8_t named = 0;
      for (unsigned b = 0; b < 8; ++b) {
        if ((done & (1u << b)) == 0 || first + b >= count) continue;
        if (first + b >= r.next_chunk) return false;
        named = static_cast<uint8_t>(named | (1u << b));
      }
      if (named == 0) return false;
      for (unsigned b = 0; b < 8; ++b)
        if ((named & (1u << b)) != 0 && r.mark_done(static_cast<uint16_t>(first + b))) ++c.chunks_acked;
      return true;
    }
    return false;
  }

  size_t size() const { return size_; }
  // Position i from the oldest (0) to the newest (size() - 1).
  const KeyframeRecord& at(size_t i) const { return slots_[order_[i]]; }

 private:
  enum class Drop { kSuperseded, kStale };
  KeyframeRecord& at(size_t i) { return slots_[order_[i]]; }

  void advance_round(KeyframeRecord& r) {
    ++r.resend_cursor;
    if (r.resend_cursor >= r.chunk_count()) close_round(r);
  }
  void close_round(KeyframeRecord& r) {
    r.round_open = false;
    ++r.resend_rounds;
  }

  void drop_at(size_t i, KeyframeCounters& c, Drop why) {
    const KeyframeRecord& r = at(i);
    if (!r.first_pass_done()) {
      c.chunks_dropped += static_cast<uint32_t>(r.chunk_count() - r.next_chunk);
      if (why == Drop::kStale)
        ++c.dropped_stale;
      else
        ++c.dropped_queue_full;
    } else if (!r.all_done()) {
      ++c.keyframes_given_up;  // sent once, waiting for re-sends: superseded or too old
    }
    remove_at(i);
  }
  void remove_at(size_t i) {
    const uint8_t slot = order_[i];
    for (size_t j = i; j + 1 < size_; ++j) order_[j] = order_[j + 1];
    --size_;
    order_[size_] = slot;
  }

  TimeUs max_age_us_ = 0;
  size_t size_ = 0;
  uint8_t order_[config::kKeyframeQueue] = {};  // slot indices, oldest first; free ones after size_
  KeyframeRecord slots_[config::kKeyframeQueue];
};

}  // namespace muitare::firmware
