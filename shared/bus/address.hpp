// Bus addresses, one string everywhere (tools, simulator, agent, server):
//   socketcan:IFNAME   a Linux SocketCAN interface, e.g. socketcan:vcan0
//   bus:NAME           the userspace bus process `muitare-canbus NAME` (kernels without CAN)
//   mem:[NAME]         an in-process MemBus (simulation); the name is only a label
#pragma once

#include <cstddef>
#include <string_view>

#include "shared/bus/error_text.hpp"
#include "shared/core/status.hpp"

namespace muitare::bus {

enum class BusKind : unsigned char { kSocketCan, kUserspace, kMem };

struct BusAddress {
  static constexpr size_t kMaxName = 63;  // a SocketCAN name is further limited to IFNAMSIZ-1 = 15
  BusKind kind = BusKind::kMem;
  char name[kMaxName + 1] = {};  // interface or bus name, NUL-terminated; may be empty only for mem:
};

// Parses an address; on failure returns kInvalidArgument and says why in `error`.
// Names: letters, digits, '_', '-', '.'; socketcan names at most 15 characters (IFNAMSIZ - 1).
Status parse_bus_address(std::string_view text, BusAddress& out, ErrorText* error);

const char* to_string(BusKind kind);  // "socketcan", "bus", "mem"

// The iface column candump prints for this address (the interface or bus name, "mem" for unnamed mem:).
const char* iface_label(const BusAddress& address);

}  // namespace muitare::bus
