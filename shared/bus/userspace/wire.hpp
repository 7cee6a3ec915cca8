// The userspace bus's wire format, shared by the bus process and its client port.
// Transport: a SOCK_SEQPACKET Unix-domain socket in the abstract namespace, "\0muitare-canbus/NAME"
// (no file to clean up, gone when the process dies). One packet is one thing, never split:
//   client -> bus: first a Hello (8 bytes, then its filters: 8 bytes each), then frames;
//   bus -> client: frames only.
//   A frame is always a whole struct canfd_frame (72 bytes); a classic frame has no CANFD_FDF flag.
// The bus applies each client's filters before it queues a frame for that client, as the kernel does
// for a CAN_RAW socket: a reader's queue holds only frames it asked for, so frames meant for other
// nodes never push its own out when it falls behind.
#pragma once

#include <sys/socket.h>
#include <sys/un.h>

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "shared/can/can_frame.hpp"

namespace muitare::bus::userspace {

constexpr uint32_t kHelloMagic = 0x4249554DU;  // the bytes "MUIB" on a little-endian host
constexpr uint8_t kWireVersion = 2;  // 2: the hello carries the client's filters
constexpr uint8_t kHelloReceiveOwn = 0x01;  // echo this client's own frames back, like CAN_RAW_RECV_OWN_MSGS
constexpr uint8_t kMaxHelloFilters = 16;

struct Hello {
  uint32_t magic = kHelloMagic;
  uint8_t version = kWireVersion;
  uint8_t flags = 0;
  uint8_t filter_count = 0;  // struct can_filter entries that follow in the same packet (CAN_RAW rule)
  uint8_t reserved = 0;
};
static_assert(sizeof(Hello) == 8, "Hello is 8 bytes on the wire");
static_assert(sizeof(can_filter) == 8, "a filter is 8 bytes on the wire");

// The whole first packet; only hello_size(head.filter_count) bytes of it are sent.
struct HelloPacket {
  Hello head;
  can_filter filters[kMaxHelloFilters] = {};
};

constexpr size_t hello_size(size_t filter_count) { return sizeof(Hello) + filter_count * sizeof(can_filter); }

constexpr const char* kAbstractPrefix = "muitare-canbus/";

// Fills `out` with the abstract socket address of bus `name`; returns the address length for
// bind()/connect(). `name` is a validated bus name (see address.hpp), so it always fits.
inline socklen_t make_socket_address(const char* name, sockaddr_un& out) {
  std::memset(&out, 0, sizeof(out));
  out.sun_family = AF_UNIX;
  const size_t prefix = std::strlen(kAbstractPrefix);
  size_t len = std::strlen(name);
  if (1 + prefix + len > sizeof(out.sun_path)) len = sizeof(out.sun_path) - 1 - prefix;
  std::memcpy(out.sun_path + 1, kAbstractPrefix, prefix);  // sun_path[0] = '\0': abstract namespace
  std::memcpy(out.sun_path + 1 + prefix, name, len);
  return static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + 1 + prefix + len);
}

}  // namespace muitare::bus::userspace
