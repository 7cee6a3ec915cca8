// Counts heap allocations in a window (malloc, calloc, realloc and, through them, operator new), by
// interposing glibc's allocator in the test binary. Off under ASan, which owns the allocator.
#pragma once

namespace muitare::firmware::malloc_counter {
bool available();
void start();
long stop();  // allocations since start()
}  // namespace muitare::firmware::malloc_counter
