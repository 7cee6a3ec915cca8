// Reset and fault handling for the Cortex-M4 image, written out (no vendor startup, no crt0):
// vector table, FPU enable, .data copy, .bss zero, stack paint, init_array, main. Faults exit QEMU
// with a distinct status so a crash shows instead of a hang.
#include <cstdint>

#include "firmware/mcu/semihosting.hpp"

extern "C" {
extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _sstack, _estack;
extern void (*__preinit_array_start[])();
extern void (*__preinit_array_end[])();
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int main();
void Reset_Handler();
void SysTick_Handler();
}

namespace {

constexpr uint32_t kStackPaint = 0xA5A5A5A5u;

[[noreturn]] void fault(uint32_t code) {
  muitare::firmware::mcu::write_line("mcu: fault");
  muitare::firmware::mcu::exit_with(code);
}

void nmi() { fault(0x10); }
void hard_fault() { fault(0x11); }
void mem_manage() { fault(0x12); }
void bus_fault() { fault(0x13); }
void usage_fault() { fault(0x14); }
void unexpected() { fault(0x15); }

}  // namespace

extern "C" void Reset_Handler() {
  // FPU: full access to CP10/CP11 before any floating-point instruction.
  volatile uint32_t* const cpacr = reinterpret_cast<volatile uint32_t*>(0xE000ED88u);
  *cpacr |= 0xFu << 20;
  asm volatile("dsb\n isb" ::: "memory");
  for (uint32_t *src = &_sidata, *dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0;
  // Paint the stack below the current frame for the high-water mark.
  uint32_t* sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  for (uint32_t* p = &_sstack; p < sp - 16; ++p) *p = kStackPaint;
  for (auto f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (auto f = __init_array_start; f < __init_array_end; ++f) (*f)();
  muitare::firmware::mcu::exit_with(static_cast<uint32_t>(main()));
}

// Bytes of stack never touched since reset (the paint still intact from the bottom up).
extern "C" uint32_t mcu_stack_unused_bytes() {
  uint32_t n = 0;
  for (const uint32_t* p = &_sstack; p < &_estack && *p == kStackPaint; ++p) n += 4;
  return n;
}
extern "C" uint32_t mcu_stack_size_bytes() {
  return static_cast<uint32_t>(reinterpret_cast<uintptr_t>(&_estack) - reinterpret_cast<uintptr_t>(&_sstack));
}

using Handler = void (*)();
// Cortex-M4 core vectors; every external interrupt goes to `unexpected` (none are enabled).
__attribute__((section(".isr_vector"), used)) const Handler kVectors[16 + 32] = {
    reinterpret_cast<Handler>(&_estack),
    Reset_Handler,
    nmi,
    hard_fault,
    mem_manage,
    bus_fault,
    usage_fault,
    nullptr, nullptr, nullptr, nullptr,
    unexpected,  // SVCall
    unexpected,  // DebugMonitor
    nullptr,
    unexpected,  // PendSV
    SysTick_Handler,
    unexpected, unexpected, unexpected, unexpected, unexpected, unexpected, unexpected, unexpected,
    unexpected, unexpected, unexpected, unexpected, unexpected, unexpected, unexpected, unexpected,
    unexpected, unexpected, unexpected, unexpected, unexpected, unexpected, unexpected, unexpected,
    unexpected, unexpected, unexpected, unexpected, unexpected, unexpected, unexpected, unexpected,
};
