// Where the hil loop sends each robot's lidar slices: one call per robot per physics step. The VLP-16
// implementation (sim/hil/vlp16_output.*) turns them into UDP data packets; NullLidarOutput drops them
// (--lidar-port-base 0: no lidar).
#pragma once

#include <cstdint>

#include "sim/simulation.hpp"

namespace muitare::sim::hil {

struct LidarOutputCounters {
  uint64_t packets_sent = 0;
  uint64_t send_errors = 0;
};

class LidarOutput {
 public:
  virtual ~LidarOutput() = default;
  // The slice robot `robot` (0-based) swept in one step; t_unix_us = CLOCK_REALTIME of chunk.stamp_us.
  virtual void emit(int robot, const LidarChunk& chunk, uint64_t t_unix_us) = 0;
  virtual LidarOutputCounters counters(int robot) const = 0;
};

class NullLidarOutput final : public LidarOutput {
 public:
  void emit(int, const LidarChunk&, uint64_t) override {}
  LidarOutputCounters counters(int) const override { return {}; }
};

}  // namespace muitare::sim::hil
