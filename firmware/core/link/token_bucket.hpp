// Token bucket for the keyframe bandwidth budget, on the injected clock. Tokens are kept in
// byte-microseconds per second (bytes x 1e6) so refills are exact integers at any rate and step size.
#pragma once

#include <cstdint>

#include "shared/core/geometry.hpp"

namespace muitare::firmware {

class TokenBucket {
 public:
  void configure(uint32_t rate_bytes_per_s, uint32_t burst_bytes, TimeUs now) {
    rate_ = rate_bytes_per_s;
    cap_ = static_cast<uint64_t>(burst_bytes) * 1'000'000u;
    tokens_ = cap_;
    last_ = now;
  }
  void refill(TimeUs now) {
    if (now <= last_) return;
    const uint64_t dt = now - last_;
    last_ = now;
    // dt is at most hours between refills; rate * dt stays far below 2^64.
    const uint64_t add = dt > 3'600'000'000ull ? cap_ : static_cast<uint64_t>(rate_) * dt;
    tokens_ = (cap_ - tokens_ < add) ? cap_ : tokens_ + add;
  }
  // Takes `bytes` if the bucket holds them (all or nothing).
  bool try_take(uint32_t bytes) {
    const uint64_t need = static_cast<uint64_t>(bytes) * 1'000'000u;
    if (need > tokens_) return false;
    tokens_ -= need;
    return true;
  }
  uint32_t available_bytes() const { return static_cast<uint32_t>(tokens_ / 1'000'000u); }
  uint32_t burst_bytes() const { return static_cast<uint32_t>(cap_ / 1'000'000u); }

 private:
  uint32_t rate_ = 0;
  uint64_t cap_ = 0;
  uint64_t tokens_ = 0;
  TimeUs last_ = 0;
};

}  // namespace muitare::firmware
