// Seeded faults for the in-process bus (fault injection): each transmitted frame may be lost,
// duplicated or held back (reordered), and the bus may go bus-off for a while. Deterministic for a
// seed: the generator is drawn in a fixed order per completed frame.
#pragma once

#include <cstdint>

#include "shared/core/geometry.hpp"

namespace muitare::bus {

struct FaultConfig {
  uint64_t seed = 1;
  double loss_probability = 0.0;       // the frame reaches no receiver
  double duplicate_probability = 0.0;  // every receiver gets it twice
  double reorder_probability = 0.0;    // the frame is held back up to reorder_window_us; later frames overtake
  TimeUs reorder_window_us = 1000;
  double bus_off_probability = 0.0;    // after a frame, the bus goes bus-off for bus_off_duration_us
  TimeUs bus_off_duration_us = 10000;
  bool any() const {
    return loss_probability > 0 || duplicate_probability > 0 || reorder_probability > 0 || bus_off_probability > 0;
  }
};

struct FaultCounters {
  uint64_t lost = 0;
  uint64_t duplicated = 0;
  uint64_t reordered = 0;
  uint64_t bus_off_periods = 0;  // random and scheduled ones that began
  uint64_t bus_off_dropped = 0;  // queued frames thrown away when the bus went off
  uint64_t bus_off_refused = 0;  // sends refused (kError) while the bus was off
};

// SplitMix64: small, seedable, the same sequence on every platform (std distributions are not).
class SplitMix64 {
 public:
  explicit SplitMix64(uint64_t seed) : state_(seed) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }  // [0, 1)
  bool chance(double p) { return p > 0 && uniform() < p; }

 private:
  uint64_t state_;
};

}  // namespace muitare::bus
