#include "firmware/mcu/systick_ticks.hpp"

namespace {

struct SysTickRegs {
  volatile uint32_t ctrl, load, val, calib;
};
SysTickRegs* const kSysTick = reinterpret_cast<SysTickRegs*>(0xE000E010u);
constexpr uint32_t kReload = 0x00FFFFFFu;

// Wraps of the 24-bit counter, counted by the interrupt: the one mutable global of the image, owned
// by the hardware timer it mirrors (the firmware core itself has none).
volatile uint32_t g_wraps = 0;

}  // namespace

extern "C" void SysTick_Handler() { g_wraps = g_wraps + 1; }

namespace muitare::firmware::mcu {

void SysTickTicks::start() {
  kSysTick->ctrl = 0;
  kSysTick->load = kReload;
  kSysTick->val = 0;
  kSysTick->ctrl = 0x7;  // enable, interrupt, CLKSOURCE = processor clock
}

uint32_t SysTickTicks::now_ticks() {
  // Re-read when a wrap happened between the two reads.
  for (;;) {
    const uint32_t w0 = g_wraps;
    const uint32_t v = kSysTick->val;
    const uint32_t w1 = g_wraps;
    if (w0 == w1) return (w0 << 24) + (kReload - v);
  }
}

}  // namespace muitare::firmware::mcu
