#include "tests/firmware/support/malloc_counter.hpp"

#include <atomic>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__)
namespace muitare::firmware::malloc_counter {
bool available() { return false; }
void start() {}
long stop() { return 0; }
}  // namespace muitare::firmware::malloc_counter
#else
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_count{0};
}  // namespace

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* malloc(size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_count.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t m) {
  if (g_counting.load(std::memory_order_relaxed)) g_count.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, m);
}
void* realloc(void* p, size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_count.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
}

namespace muitare::firmware::malloc_counter {
bool available() { return true; }
void start() {
  g_count = 0;
  g_counting = true;
}
long stop() {
  g_counting = false;
  return g_count.load();
}
}  // namespace muitare::firmware::malloc_counter
#endif
