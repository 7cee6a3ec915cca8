// A bounded FIFO of CAN frames with its capacity chosen at start (--queue N) and allocated once:
// the bridge never grows. A push into a full queue is refused and counted (the frame is dropped, as a
// CAN controller drops what it cannot buffer).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "shared/can/can_frame.hpp"
#include "shared/core/geometry.hpp"

namespace muitare::canbridge {

struct QueuedFrame {
  can::Frame frame;
  TimeUs enqueued_us = 0;  // CLOCK_MONOTONIC when it entered the queue (batching deadline, latency)
};

class FrameQueue {
 public:
  explicit FrameQueue(size_t capacity) : items_(capacity > 0 ? capacity : 1) {}

  size_t size() const { return size_; }
  size_t capacity() const { return items_.size(); }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == items_.size(); }
  uint64_t dropped() const { return dropped_; }

  // False (and counted) when full.
  bool push(const can::Frame& frame, TimeUs now_us) {
    if (full()) {
      ++dropped_;
      return false;
    }
    items_[(head_ + size_) % items_.size()] = QueuedFrame{frame, now_us};
    ++size_;
    return true;
  }
  const QueuedFrame& front() const { return items_[head_]; }
  const QueuedFrame& at(size_t i) const { return items_[(head_ + i) % items_.size()]; }
  void pop() {
    if (size_ == 0) return;
    head_ = (head_ + 1) % items_.size();
    --size_;
  }
  // Empties the queue and returns how many frames were in it (the caller counts why they went).
  size_t clear() {
    const size_t n = size_;
    head_ = 0;
    size_ = 0;
    return n;
  }

 private:
  std::vector<QueuedFrame> items_;
  size_t head_ = 0;
  size_t size_ = 0;
  uint64_t dropped_ = 0;
};

}  // namespace muitare::canbridge
