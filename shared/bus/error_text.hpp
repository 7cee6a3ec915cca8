// A short human-readable reason for a failure, in a fixed buffer (no heap, no exceptions).
// Functions that can fail for reasons a user must read (bad address, missing kernel module, bus not
// running) return a Status and fill one of these, so tools can print exactly what went wrong.
#pragma once

#include <cstdarg>
#include <cstdio>

namespace muitare::bus {

struct ErrorText {
  char text[256] = {};

  void set(const char* format, ...) __attribute__((format(printf, 2, 3))) {
    va_list args;
    va_start(args, format);
    std::vsnprintf(text, sizeof(text), format, args);
    va_end(args);
  }
  const char* c_str() const { return text; }
};

// Fills `error` when it is non-null; every failing function here takes an optional ErrorText*.
#define MUITARE_BUS_ERROR(error, ...)          \
  do {                                         \
    if ((error) != nullptr) (error)->set(__VA_ARGS__); \
  } while (0)

}  // namespace muitare::bus
