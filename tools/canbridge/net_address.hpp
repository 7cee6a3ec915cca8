// Network addresses on the command line: HOST:PORT (the peer), [ADDR:]PORT (where to listen), and
// HOST[,HOST...] (the allow-list). IPv4 only (names are resolved once, at start, to IPv4).
#pragma once

#include <netinet/in.h>

#include <cstddef>
#include <string_view>

#include "shared/bus/error_text.hpp"

namespace muitare::canbridge {

// HOST:PORT, HOST a name or dotted IPv4, PORT 1..65535.
bool parse_host_port(std::string_view text, sockaddr_in& out, bus::ErrorText* error);
// [ADDR:]PORT; ADDR defaults to 0.0.0.0 (every interface); PORT 0 lets the kernel choose.
bool parse_listen_address(std::string_view text, sockaddr_in& out, bus::ErrorText* error);
// Resolves one host name or dotted address to IPv4.
bool resolve_host(std::string_view host, in_addr& out, bus::ErrorText* error);

// Peers whose datagrams (UDP) or connections (TCP) are accepted. Empty = everyone.
class AllowList {
 public:
  static constexpr size_t kMaxHosts = 32;
  // Adds HOST[,HOST...]; false when a host does not resolve or the list is full.
  bool add_hosts(std::string_view comma_separated, bus::ErrorText* error);
  bool add(in_addr host);
  bool allows(in_addr host) const;
  size_t size() const { return count_; }
  bool empty() const { return count_ == 0; }

 private:
  in_addr hosts_[kMaxHosts] = {};
  size_t count_ = 0;
};

// "a.b.c.d:port" in a caller's buffer (at least 22 bytes).
const char* format_address(const sockaddr_in& address, char* buffer, size_t size);

}  // namespace muitare::canbridge
