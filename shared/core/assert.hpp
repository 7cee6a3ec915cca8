// One assertion macro for programming errors (broken invariants, not bad input: bad input is a Status).
// The handler is replaceable: tests install one that records, the MCU build one that halts safely.
#pragma once

namespace muitare {

using AssertHandler = void (*)(const char* expr, const char* file, int line);

// Installs a handler and returns the previous one. The default prints to stderr (host) and aborts.
AssertHandler set_assert_handler(AssertHandler handler);
[[noreturn]] void assert_failed(const char* expr, const char* file, int line);

}  // namespace muitare

#define MUITARE_ASSERT(expr) \
  ((expr) ? static_cast<void>(0) : ::muitare::assert_failed(#expr, __FILE__, __LINE__))
