# shared/bus: every CAN bus behind can::Port (SocketCAN, userspace bus, in-process MemBus), bus
# addresses and can-utils frame text. Linux-only (sockets); embedded style (no exceptions, no RTTI).
add_library(muitare_bus STATIC
  address.cpp
  fd_send.cpp
  open_port.cpp
  pollable_port.cpp
  mem/frame_timing.cpp
  mem/mem_bus.cpp
  socketcan/socketcan_port.cpp
  text/frame_text.cpp
  userspace/bus_server.cpp
  userspace/userspace_port.cpp)
target_link_libraries(muitare_bus PUBLIC muitare_shared_core)
muitare_embedded(muitare_bus)
# Sanitizer builds only: emit RTTI so that RTTI-enabled users (server, sim, tests) link under UBSan's
# vptr check, which needs the typeinfo of the bus classes. Release builds stay without RTTI.
if(MUITARE_SAN)
  target_compile_options(muitare_bus PRIVATE -frtti)
endif()
