// The ports the core talks through besides CAN (shared/can/can_port.hpp): the drive and an execution
// tick source. Each target implements them: the simulator calls its vehicle model, a real robot sends
// the velocity-command CAN message to its drive controller, the MCU reads SysTick.
#pragma once

#include <cstdint>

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

}  // namespace muitare::firmware
