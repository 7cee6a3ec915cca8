// SysTick as the TickSource of the MCU image. Under `qemu -icount shift=0` one instruction is 1 ns of
// virtual time and SysTick runs on the 25 MHz CPU clock of mps2-an386, so one tick is 40 instructions
// (deterministic; an instruction count, not cycles: the M4 needs about 1.2-1.4 cycles per instruction).
#pragma once

#include <cstdint>

#include "firmware/core/ports.hpp"

namespace muitare::firmware::mcu {

inline constexpr uint32_t kInstructionsPerTick = 40;

class SysTickTicks : public TickSource {
 public:
  void start();                 // 24-bit down counter at full reload, interrupt on wrap
  uint32_t now_ticks() override;  // monotonic ticks since start (wraps at 2^32)
};

}  // namespace muitare::firmware::mcu
