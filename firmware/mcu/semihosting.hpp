// ARM semihosting (bkpt 0xab) for QEMU: text to the host's stdout through ":tt", exit with a status.
#pragma once

#include <cstddef>
#include <cstdint>

namespace muitare::firmware::mcu {

void write_stdout(const char* text, size_t n);
void write_line(const char* text);  // appends '\n'
[[noreturn]] void exit_with(uint32_t code);  // SYS_EXIT_EXTENDED: QEMU exits with `code`

}  // namespace muitare::firmware::mcu
