// The MCU's MUITARE_ASSERT policy (replaces shared/core/assert.cpp, whose default prints with stdio):
// report over semihosting and halt with exit status 0x20.
#include "firmware/mcu/semihosting.hpp"
#include "shared/core/assert.hpp"

namespace muitare {
namespace {

void report(const char* expr, const char* file, int) {
  firmware::mcu::write_stdout("assertion failed: ", 18);
  firmware::mcu::write_line(expr);
  firmware::mcu::write_line(file);
}

AssertHandler g_handler = &report;

}  // namespace

AssertHandler set_assert_handler(AssertHandler handler) {
  AssertHandler previous = g_handler;
  g_handler = handler != nullptr ? handler : &report;
  return previous;
}

void assert_failed(const char* expr, const char* file, int line) {
  g_handler(expr, file, line);
  firmware::mcu::exit_with(0x20);
}

}  // namespace muitare
