// Opens a port from a bus address string (see address.hpp): the one way tools, agent, server and
// simulator get a CAN port, so switching bus is switching a string.
#pragma once

#include <memory>
#include <string_view>

#include "shared/bus/address.hpp"
#include "shared/bus/error_text.hpp"
#include "shared/bus/mem/mem_bus.hpp"
#include "shared/bus/pollable_port.hpp"
#include "shared/bus/port_options.hpp"

namespace muitare::bus {

// socketcan: and bus: addresses (ports a process can poll). mem: is refused with an explanation.
std::unique_ptr<PollablePort> open_os_port(const BusAddress& address, const PortOptions& options, ErrorText* error);
std::unique_ptr<PollablePort> open_os_port(std::string_view address, const PortOptions& options, ErrorText* error);

// Any address; a mem: address attaches to `mem_bus`, which must then be non-null.
std::unique_ptr<can::Port> open_port(std::string_view address, const PortOptions& options, MemBus* mem_bus,
                                     ErrorText* error);

}  // namespace muitare::bus
