// The ports the core talks through besides CAN (shared/can/can_port.hpp): the drive and an execution
// tick source. Each target implements them: the simulator calls its vehicle model, a real robot sends
// the velocity-command CAN message to its drive controller, the MCU reads SysTick.
#pragma once

#include <cstddef>
#include <cstdint>

#include "shared/core/geometry.hpp"

namespace muitare::firmware {

// Velocity command out to the wheels (unicycle form; the drive controller maps it to wheel speeds).
class Drive {
 public:
  virtual ~Drive() = default;
  // forward_mps: base-frame x speed, metres/second; yaw_rate_rps: counter-clockwise, radians/second.
  // Called once per control period; (0, 0) means stop.
  virtual void command(float forward_mps, float yaw_rate_rps) = 0;
};

// A free-running counter for measuring how long tasks take (not the scheduling clock, which is
// injected into step()). Linux: nanoseconds of the steady clock; MCU: SysTick ticks.
class TickSource {
 public:
  virtual ~TickSource() = default;
  virtual uint32_t now_ticks() = 0;  // wraps; differences are taken modulo 2^32
};

// The scheduling clock of a target (monotonic microseconds). The core never reads it: the main loop
// of each target does and passes the time into Agent::step() and the inputs.
class Clock {
 public:
  virtual ~Clock() = default;
  virtual TimeUs now_us() = 0;
};

// One chunk of a scan as a lidar driver delivers it (points in the sensor frame S). The points stay
// valid until the next next_chunk() call; the main loop hands them to Agent::on_scan_chunk() and, on
// end_of_scan, calls Agent::on_end_of_scan().
struct ScanChunk {
  const LidarPoint* points = nullptr;
  size_t count = 0;
  TimeUs stamp_us = 0;      // time of the chunk's last point
  bool end_of_scan = false; // this chunk completes the scan (it may hold no points)
};

class LidarSource {
 public:
  virtual ~LidarSource() = default;
  // Non-blocking: true and a chunk when one is ready.
  virtual bool next_chunk(ScanChunk& out) = 0;
};

}  // namespace muitare::firmware
