// The one port every bus implements (SocketCAN, userspace bus, in-process bus, the MCU's controller).
// Modelled on ArduPilot's AP_HAL::CANIface: send() with a deadline says sent / no space / error,
// receive() never blocks, and the port keeps counters.
#pragma once

#include <cstdint>

#include "shared/can/can_frame.hpp"
#include "shared/core/geometry.hpp"

namespace muitare::can {

enum class SendResult : uint8_t {
  kSent,     // accepted for transmission
  kNoSpace,  // queue full until the deadline passed; the frame was not sent (counted)
  kError,    // the bus or the OS failed (counted)
};

enum class ReceiveResult : uint8_t {
  kFrame,  // a frame was written to the output
  kEmpty,  // nothing to read now
  kError,  // the bus or the OS failed (counted)
};

struct PortCounters {
  uint64_t tx_frames = 0;
  uint64_t rx_frames = 0;
  uint64_t tx_overflows = 0;  // sends refused for lack of space
  uint64_t rx_overflows = 0;  // frames lost because the receive side was full
  uint64_t errors = 0;        // OS/bus errors, error frames
};

class Port {
 public:
  virtual ~Port() = default;
  // deadline_us is on the port's clock (monotonic for OS ports, simulated time for the in-process
  // bus); a deadline at or before now means "try once, do not wait".
  virtual SendResult send(const Frame& frame, TimeUs deadline_us) = 0;
  // Non-blocking. On kFrame, `timestamp_us` (if non-null) is the reception time on the port's clock.
  virtual ReceiveResult receive(Frame& out, TimeUs* timestamp_us) = 0;
  virtual const PortCounters& counters() const = 0;
};

}  // namespace muitare::can
