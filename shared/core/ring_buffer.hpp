// A FIFO with its capacity in the type and no heap. push() refuses when full (returns kNoSpace and
// counts it); the lossy variant that drops the oldest says so in its name: push_overwrite().
#pragma once

#include <cstddef>
#include <cstdint>

#include "shared/core/assert.hpp"
#include "shared/core/status.hpp"

namespace muitare {

template <typename T, size_t N>
class RingBuffer {
  static_assert(N > 0, "a RingBuffer needs a capacity");

 public:
  static constexpr size_t kCapacity = N;

  size_t size() const { return size_; }
  static constexpr size_t capacity() { return N; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == N; }
  uint32_t overflows() const { return overflows_; }  // refused pushes
  uint32_t overwritten() const { return overwritten_; }  // oldest elements dropped by push_overwrite

  Status push(const T& value) {
    if (size_ == N) {
      ++overflows_;
      return Status::kNoSpace;
    }
    items_[(head_ + size_) % N] = value;
    ++size_;
    return Status::kOk;
  }

  // Lossy: when full, drops the oldest element to make room (counted in overwritten()).
  void push_overwrite(const T& value) {
    if (size_ == N) {
      head_ = (head_ + 1) % N;
      --size_;
      ++overwritten_;
    }
    items_[(head_ + size_) % N] = value;
    ++size_;
  }

  Status pop(T& out) {
    if (size_ == 0) return Status::kEmpty;
    out = items_[head_];
    head_ = (head_ + 1) % N;
    --size_;
    return Status::kOk;
  }

  const T& front() const {
    MUITARE_ASSERT(size_ > 0);
    return items_[head_];
  }
  // i-th oldest element, 0 = front.
  const T& at(size_t i) const {
    MUITARE_ASSERT(i < size_);
    return items_[(head_ + i) % N];
  }

  void clear() {
    head_ = 0;
    size_ = 0;
  }

 private:
  T items_[N] = {};
  size_t head_ = 0;
  size_t size_ = 0;
  uint32_t overflows_ = 0;
  uint32_t overwritten_ = 0;
};

}  // namespace muitare
