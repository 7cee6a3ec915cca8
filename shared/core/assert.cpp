#include "shared/core/assert.hpp"

#include <cstdio>
#include <cstdlib>

namespace muitare {
namespace {

void default_handler(const char* expr, const char* file, int line) {
  std::fprintf(stderr, "assertion failed: %s at %s:%d\n", expr, file, line);
}

AssertHandler g_handler = &default_handler;  // process-wide by nature: one policy per image

}  // namespace

AssertHandler set_assert_handler(AssertHandler handler) {
  AssertHandler previous = g_handler;
  g_handler = handler ? handler : &default_handler;
  return previous;
}

void assert_failed(const char* expr, const char* file, int line) {
  g_handler(expr, file, line);
  // A handler may record and return (tests); the broken invariant still must not continue.
  std::abort();
}

}  // namespace muitare
