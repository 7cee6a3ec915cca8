#include "firmware/mcu/semihosting.hpp"

#include <cstring>

namespace muitare::firmware::mcu {
namespace {

constexpr uint32_t kSysOpen = 0x01;
constexpr uint32_t kSysWrite = 0x05;
constexpr uint32_t kSysExitExtended = 0x20;
constexpr uint32_t kAdpStoppedApplicationExit = 0x20026;

uint32_t call(uint32_t op, const void* args) {
  register uint32_t r0 asm("r0") = op;
  register const void* r1 asm("r1") = args;
  asm volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

int32_t stdout_handle() {
  // Opened on first use; a static of the image (one console), not of the firmware core.
  static int32_t handle = -1;
  if (handle < 0) {
    static const char kTt[] = ":tt";
    const uint32_t args[3] = {reinterpret_cast<uint32_t>(kTt), 4 /* "w" */, 3 /* strlen */};
    handle = static_cast<int32_t>(call(kSysOpen, args));
  }
  return handle;
}

}  // namespace

void write_stdout(const char* text, size_t n) {
  const uint32_t args[3] = {static_cast<uint32_t>(stdout_handle()), reinterpret_cast<uint32_t>(text),
                            static_cast<uint32_t>(n)};
  call(kSysWrite, args);
}

void write_line(const char* text) {
  write_stdout(text, std::strlen(text));
  write_stdout("\n", 1);
}

void exit_with(uint32_t code) {
  const uint32_t args[2] = {kAdpStoppedApplicationExit, code};
  for (;;) call(kSysExitExtended, args);
}

}  // namespace muitare::firmware::mcu
