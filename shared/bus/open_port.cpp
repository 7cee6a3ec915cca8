#include "shared/bus/open_port.hpp"

#include "shared/bus/socketcan/socketcan_port.hpp"
#include "shared/bus/userspace/userspace_port.hpp"

namespace muitare::bus {

std::unique_ptr<PollablePort> open_os_port(const BusAddress& address, const PortOptions& options, ErrorText* error) {
  switch (address.kind) {
    case BusKind::kSocketCan: return SocketCanPort::open(address.name, options, error);
    case BusKind::kUserspace: return UserspaceBusPort::open(address.name, options, error);
    case BusKind::kMem:
      MUITARE_BUS_ERROR(error, "mem: is an in-process bus; it exists only inside one program (the simulator), "
                        "use socketcan:IFNAME or bus:NAME here");
      return nullptr;
  }
  return nullptr;
}

std::unique_ptr<PollablePort> open_os_port(std::string_view address, const PortOptions& options, ErrorText* error) {
  BusAddress parsed;
  if (parse_bus_address(address, parsed, error) != Status::kOk) return nullptr;
  return open_os_port(parsed, options, error);
}

std::unique_ptr<can::Port> open_port(std::string_view address, const PortOptions& options, MemBus* mem_bus,
                                     ErrorText* error) {
  BusAddress parsed;
  if (parse_bus_address(address, parsed, error) != Status::kOk) return nullptr;
  if (parsed.kind == BusKind::kMem) {
    if (mem_bus == nullptr) {
      MUITARE_BUS_ERROR(error, "mem: needs an in-process MemBus from the caller; none was given");
      return nullptr;
    }
    return mem_bus->attach(options);
  }
  return open_os_port(parsed, options, error);
}

}  // namespace muitare::bus
