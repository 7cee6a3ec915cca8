// A map from packed 64-bit grid keys (voxel_key.hpp) to 32-bit values: open addressing with linear probing
// in one flat array, power-of-two capacity, load at most 1/2, no erase. It replaces std::unordered_map on the
// world model's per-point paths: one probe into a contiguous array instead of a bucket list and a node per
// entry (find/rehash of the node-based map was 6.6 % of a full garage run).
// Keys must not be kEmptyKey; pack_key never produces it (bit 63 of a packed key is always 0).
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace muitare::explore {

class FlatKeyMap {
 public:
  static constexpr uint64_t kEmptyKey = ~uint64_t{0};

  explicit FlatKeyMap(size_t expected = 16) { rehash(capacity_for(expected)); }

  size_t size() const { return size_; }

  // The value stored for key, or nullptr.
  const uint32_t* find(uint64_t key) const {
    for (size_t i = slot(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) return &values_[i];
      if (keys_[i] == kEmptyKey) return nullptr;
    }
  }
  uint32_t* find(uint64_t key) { return const_cast<uint32_t*>(std::as_const(*this).find(key)); }

  // Inserts (key, value) unless key is present; returns the stored value and whether it was inserted.
  std::pair<uint32_t*, bool> try_emplace(uint64_t key, uint32_t value) {
    if (2 * (size_ + 1) > keys_.size()) rehash(2 * keys_.size());
    size_t i = slot(key);
    for (; keys_[i] != kEmptyKey; i = (i + 1) & mask_) {
      if (keys_[i] == key) return {&values_[i], false};
    }
    keys_[i] = key;
    values_[i] = value;
    ++size_;
    return {&values_[i], true};
  }

 private:
  static size_t capacity_for(size_t n) {
    size_t c = 16;
    while (c < 2 * n) c *= 2;
    return c;
  }
  // splitmix64's finalizer: packed keys differ in a few low bits of each 21-bit field; this spreads them.
  size_t slot(uint64_t k) const {
    k ^= k >> 30;
    k *= 0xbf58476d1ce4e5b9ULL;
    k ^= k >> 27;
    k *= 0x94d049bb133111ebULL;
    k ^= k >> 31;
    return static_cast<size_t>(k) & mask_;
  }
  void rehash(size_t capacity) {
    std::vector<uint64_t> old_keys(capacity, kEmptyKey);
    std::vector<uint32_t> old_values(capacity, 0);
    old_keys.swap(keys_);
    old_values.swap(values_);
    mask_ = capacity - 1;
    for (size_t i = 0; i < old_keys.size(); ++i) {
      if (old_keys[i] == kEmptyKey) continue;
      size_t j = slot(old_keys[i]);
      while (keys_[j] != kEmptyKey) j = (j + 1) & mask_;
      keys_[j] = old_keys[i];
      values_[j] = old_values[i];
    }
  }

  std::vector<uint64_t> keys_;
  std::vector<uint32_t> values_;
  size_t mask_ = 0;
  size_t size_ = 0;
};

}  // namespace muitare::explore
