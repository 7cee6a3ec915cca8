// Frames as text, in can-utils 2020.11 syntax (lib.c parse_canframe / sprint_canframe), and candump
// log lines. Used by muitare-cansend, muitare-candump and the simulator's candump log.
//   123#DEADBEEF        classic frame, 11-bit id (3 hex digits), 0..8 data bytes ('.' may separate bytes)
//   1F334455#11.22      classic frame, 29-bit id (8 hex digits)
//   123#R  123#R3       remote frame (optional length digit)
//   123##1DEADBEEF      CAN FD frame: after '##' one hex digit of flags (1 = BRS, 2 = ESI), then 0..64 bytes
//                       (a flags digit with bit 8 set is refused; bit 4, FDF, is implied by "##")
//   log line: (1607954412.123456) vcan0 123#DEADBEEF
// Stricter than can-utils where it would send something else than written: an 11-bit id above 7FF, a
// 29-bit id above 1FFFFFFF, too many bytes, or a lone hex digit are errors, not silently cut.
// Like can-utils' cansend, an FD payload whose length is no FD length (e.g. 9) is padded with zeros
// to the next one (12).
#pragma once

#include <cstddef>
#include <string_view>

#include "shared/bus/error_text.hpp"
#include "shared/can/can_frame.hpp"
#include "shared/core/geometry.hpp"
#include "shared/core/status.hpp"

namespace muitare::bus {

Status parse_frame_text(std::string_view text, can::Frame& out, ErrorText* error);

// Enough for a 64-byte FD frame: 8 + 2 + 1 + 128 characters and the NUL.
constexpr size_t kFrameTextMax = 144;
// Writes the can-utils text of `frame` (upper-case hex, no separators); returns its length.
size_t format_frame_text(const can::Frame& frame, char* buf, size_t size);

// "(sec.usec) iface frame", what `candump -l` writes and canplayer/log2asc read; time in
// microseconds since the Unix epoch (or since the start of a simulation). Returns the length.
size_t format_log_line(TimeUs time_us, const char* iface, const can::Frame& frame, char* buf, size_t size);

// Reads a log line back (anything after the frame is ignored, e.g. a decoded description).
Status parse_log_line(std::string_view line, TimeUs& time_us, char* iface, size_t iface_size, can::Frame& frame,
                      ErrorText* error);

}  // namespace muitare::bus
