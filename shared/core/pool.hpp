// An O(1) object pool with its capacity in the type and no heap. acquire() returns nullptr when
// exhausted and counts it; release() takes back only pointers it handed out.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <utility>

#include "shared/core/assert.hpp"

namespace muitare {

template <typename T, size_t N>
class Pool {
  static_assert(N > 0 && N < 0xFFFF, "pool capacity out of range");

 public:
  Pool() {
    for (size_t i = 0; i < N; ++i) next_free_[i] = static_cast<uint16_t>(i + 1);
  }
  Pool(const Pool&) = delete;
  Pool& operator=(const Pool&) = delete;
  ~Pool() {
    for (size_t i = 0; i < N; ++i)
      if (in_use_[i]) slot(i)->~T();
  }

  static constexpr size_t capacity() { return N; }
  size_t in_use() const { return in_use_count_; }
  uint32_t exhausted() const { return exhausted_; }  // acquire() calls refused

  template <typename... Args>
  T* acquire(Args&&... args) {
    if (free_head_ == N) {
      ++exhausted_;
      return nullptr;
    }
    const size_t i = free_head_;
    free_head_ = next_free_[i];
    in_use_[i] = true;
    ++in_use_count_;
    return new (slot(i)) T(std::forward<Args>(args)...);
  }

  void release(T* object) {
    const size_t i = index_of(object);
    MUITARE_ASSERT(i < N && in_use_[i]);
    object->~T();
    in_use_[i] = false;
    --in_use_count_;
    next_free_[i] = static_cast<uint16_t>(free_head_);
    free_head_ = i;
  }

  bool owns(const T* object) const { return index_of(object) < N; }

 private:
  T* slot(size_t i) { return reinterpret_cast<T*>(storage_ + i * sizeof(T)); }
  size_t index_of(const T* object) const {
    const auto* p = reinterpret_cast<const unsigned char*>(object);
    if (p < storage_ || p >= storage_ + N * sizeof(T)) return N;
    const size_t offset = static_cast<size_t>(p - storage_);
    return offset % sizeof(T) == 0 ? offset / sizeof(T) : N;
  }

  alignas(T) unsigned char storage_[N * sizeof(T)];
  uint16_t next_free_[N];
  bool in_use_[N] = {};
  size_t free_head_ = 0;
  size_t in_use_count_ = 0;
  uint32_t exhausted_ = 0;
};

}  // namespace muitare
