// The bounded queue of keyframes waiting for bandwidth. A new keyframe pushes out the oldest unsent
// one when the queue is full, and a keyframe still unsent max_age_us after its scan is dropped as
// stale: under a starved link the agent sends fresh data late rather than old data forever. Every
// drop is counted (keyframes and the chunks that never went out).
#pragma once

#include <cstddef>

#include "firmware/config.hpp"
#include "firmware/core/agent_counters.hpp"
#include "firmware/core/keyframe/keyframe_record.hpp"

namespace muitare::firmware {

class KeyframeOutbox {
 public:
  void configure(TimeUs max_age_us) {
    max_age_us_ = max_age_us;
    head_ = 0;
    size_ = 0;
  }

  // A slot for the next keyframe, filled in place (no 6 KiB copy); push() makes it visible.
  // When the queue is full the oldest keyframe is dropped now.
  KeyframeRecord& reserve(KeyframeCounters& c) {
    if (size_ == config::kKeyframeQueue) drop_front(c, /*stale=*/false);
    KeyframeRecord& r = slots_[(head_ + size_) % config::kKeyframeQueue];
    r.next_chunk = 0;
    return r;
  }
  void push() { ++size_; }

  // The keyframe whose next chunk goes out now, after dropping stale ones; nullptr when none.
  KeyframeRecord* front(TimeUs now, KeyframeCounters& c) {
    while (size_ > 0) {
      KeyframeRecord& r = slots_[head_];
      if (now > r.stamp_us && now - r.stamp_us > max_age_us_) {
        drop_front(c, /*stale=*/true);
        continue;
      }
      return &r;
    }
    return nullptr;
  }

  // The front keyframe's next chunk was handed to the transport.
  void chunk_sent(KeyframeCounters& c) {
    KeyframeRecord& r = slots_[head_];
    ++r.next_chunk;
    ++c.chunks_sent;
    if (r.next_chunk >= r.chunk_count()) {
      ++c.sent;
      pop();
    }
  }

  // The front keyframe's next chunk could not be encoded or handed over: skip it (counted as dropped).
  void chunk_failed(KeyframeCounters& c) {
    KeyframeRecord& r = slots_[head_];
    ++r.next_chunk;
    ++c.chunks_dropped;
    if (r.next_chunk >= r.chunk_count()) pop();
  }

  size_t size() const { return size_; }

 private:
  void drop_front(KeyframeCounters& c, bool stale) {
    const KeyframeRecord& r = slots_[head_];
    c.chunks_dropped += static_cast<uint32_t>(r.chunk_count() - r.next_chunk);
    if (stale)
      ++c.dropped_stale;
    else
      ++c.dropped_queue_full;
    pop();
  }
  void pop() {
    head_ = (head_ + 1) % config::kKeyframeQueue;
    --size_;
  }

  TimeUs max_age_us_ = 0;
  size_t head_ = 0;
  size_t size_ = 0;
  KeyframeRecord slots_[config::kKeyframeQueue];
};

}  // namespace muitare::firmware
