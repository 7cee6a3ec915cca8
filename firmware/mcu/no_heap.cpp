// The image never allocates (the link refuses malloc and new), but every class with a virtual
// destructor gets a "deleting destructor" that names operator delete. These definitions satisfy that
// reference without pulling in free(); reaching one is a bug and halts with status 0x21.
#include <cstddef>

#include "firmware/mcu/semihosting.hpp"

void operator delete(void*) noexcept { muitare::firmware::mcu::exit_with(0x21); }
void operator delete(void*, std::size_t) noexcept { muitare::firmware::mcu::exit_with(0x21); }
