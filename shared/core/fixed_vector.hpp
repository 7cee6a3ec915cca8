// A vector with its capacity in the type and no heap: FixedVector<T, N>.
// FixedVectorView<T> is the capacity-free base, so one function can serve every capacity
// (as ETL's ivector does). A push that does not fit returns Status::kNoSpace and counts it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <type_traits>
#include <utility>

#include "shared/core/assert.hpp"
#include "shared/core/status.hpp"

namespace muitare {

template <typename T>
class FixedVectorView {
 public:
  using value_type = T;
  using iterator = T*;
  using const_iterator = const T*;

  FixedVectorView(const FixedVectorView&) = delete;
  FixedVectorView& operator=(const FixedVectorView&) = delete;

  size_t size() const { return size_; }
  size_t capacity() const { return capacity_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == capacity_; }
  // Pushes refused because the vector was full, since construction or the last reset_overflows().
  uint32_t overflows() const { return overflows_; }
  void reset_overflows() { overflows_ = 0; }

  T* data() { return data_; }
  const T* data() const { return data_; }
  T* begin() { return data_; }
  T* end() { return data_ + size_; }
  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }

  T& operator[](size_t i) {
    MUITARE_ASSERT(i < size_);
    return data_[i];
  }
  const T& operator[](size_t i) const {
    MUITARE_ASSERT(i < size_);
    return data_[i];
  }
  T& back() {
    MUITARE_ASSERT(size_ > 0);
    return data_[size_ - 1];
  }
  const T& back() const {
    MUITARE_ASSERT(size_ > 0);
    return data_[size_ - 1];
  }

  Status push_back(const T& value) { return emplace_back(value); }
  Status push_back(T&& value) { return emplace_back(std::move(value)); }

  template <typename... Args>
  Status emplace_back(Args&&... args) {
    if (size_ == capacity_) {
      ++overflows_;
      return Status::kNoSpace;
    }
    new (data_ + size_) T(std::forward<Args>(args)...);
    ++size_;
    return Status::kOk;
  }

  void pop_back() {
    MUITARE_ASSERT(size_ > 0);
    --size_;
    data_[size_].~T();
  }

  void clear() {
    while (size_ > 0) pop_back();
  }

  // Shrinks to n elements (n <= size()); grows with default-constructed elements up to capacity.
  Status resize(size_t n) {
    if (n > capacity_) {
      ++overflows_;
      return Status::kNoSpace;
    }
    while (size_ > n) pop_back();
    while (size_ < n) {
      new (data_ + size_) T();
      ++size_;
    }
    return Status::kOk;
  }

  // Removes element i by moving the last one into its place (O(1), order not kept).
  void swap_remove(size_t i) {
    MUITARE_ASSERT(i < size_);
    if (i != size_ - 1) data_[i] = std::move(data_[size_ - 1]);
    pop_back();
  }

  // Copies [first, last) in; all or nothing.
  Status assign(const T* first, const T* last) {
    const size_t n = static_cast<size_t>(last - first);
    if (n > capacity_) {
      ++overflows_;
      return Status::kNoSpace;
    }
    clear();
    for (const T* p = first; p != last; ++p) new (data_ + size_++) T(*p);
    return Status::kOk;
  }

 protected:
  FixedVectorView(T* data, size_t capacity) : data_(data), capacity_(capacity) {}
  ~FixedVectorView() = default;

 private:
  T* data_;
  size_t capacity_;
  size_t size_ = 0;
  uint32_t overflows_ = 0;
};

template <typename T, size_t N>
class FixedVector : public FixedVectorView<T> {
  static_assert(N > 0, "a FixedVector needs a capacity");

 public:
  static constexpr size_t kCapacity = N;

  FixedVector() : FixedVectorView<T>(reinterpret_cast<T*>(storage_), N) {}
  FixedVector(const FixedVector& other) : FixedVector() { this->assign(other.begin(), other.end()); }
  FixedVector& operator=(const FixedVector& other) {
    if (this != &other) this->assign(other.begin(), other.end());
    return *this;
  }
  ~FixedVector() { this->clear(); }

 private:
  alignas(T) unsigned char storage_[N * sizeof(T)];
};

}  // namespace muitare
