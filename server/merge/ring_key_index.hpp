// Retrieval of Scan Context candidates by ring key through a nanoflann k-d tree that grows as keyframes
// arrive (nanoflann 1.4 dynamic index: a forest of static trees, logarithmic insertion).
#pragma once

#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

namespace muitare::server::merge {

class RingKeyIndex {
 public:
  explicit RingKeyIndex(int dimension);
  ~RingKeyIndex();
  RingKeyIndex(RingKeyIndex&&) noexcept;
  RingKeyIndex& operator=(RingKeyIndex&&) noexcept;

  // Adds a key (length = dimension, else ignored and false); its index is the insertion order.
  bool add(const std::vector<float>& key);
  // Up to k nearest stored keys: (index, squared L2 distance), nearest first.
  std::vector<std::pair<size_t, float>> nearest(const std::vector<float>& key, size_t k) const;
  size_t size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace muitare::server::merge
