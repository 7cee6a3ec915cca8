#include "tools/canbridge/net_address.hpp"

#include <arpa/inet.h>
#include <netdb.h>

#include <cstdio>
#include <cstring>
#include <string>

namespace muitare::canbridge {
namespace {

bool parse_port(std::string_view text, bool allow_zero, uint16_t& out) {
  if (text.empty() || text.size() > 5) return false;
  unsigned v = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<unsigned>(c - '0');
  }
  if (v > 65535 || (v == 0 && !allow_zero)) return false;
  out = static_cast<uint16_t>(v);
  return true;
}

}  // namespace

bool resolve_host(std::string_view host, in_addr& out, bus::ErrorText* error) {
  if (host.empty() || host.size() > 253) {
    MUITARE_BUS_ERROR(error, "empty or overlong host name");
    return false;
  }
  const std::string name(host);
  if (inet_pton(AF_INET, name.c_str(), &out) == 1) return true;
  addrinfo hints{};
  hints.ai_family = AF_INET;
  addrinfo* found = nullptr;
  const int rc = getaddrinfo(name.c_str(), nullptr, &hints, &found);
  if (rc != 0 || found == nullptr) {
    MUITARE_BUS_ERROR(error, "cannot resolve host '%s' to IPv4: %s", name.c_str(), gai_strerror(rc));
    return false;
  }
  out = reinterpret_cast<const sockaddr_in*>(found->ai_addr)->sin_addr;
  freeaddrinfo(found);
  return true;
}

bool parse_host_port(std::string_view text, sockaddr_in& out, bus::ErrorText* error) {
  const size_t colon = text.rfind(':');
  uint16_t port = 0;
  if (colon == std::string_view::npos || !parse_port(text.substr(colon + 1), false, port)) {
    MUITARE_BUS_ERROR(error, "'%.*s' is not HOST:PORT (PORT 1-65535)", static_cast<int>(text.size()), text.data());
    return false;
  }
  out = sockaddr_in{};
  out.sin_family = AF_INET;
  out.sin_port = htons(port);
  return resolve_host(text.substr(0, colon), out.sin_addr, error);
}

bool parse_listen_address(std::string_view text, sockaddr_in& out, bus::ErrorText* error) {
  const size_t colon = text.rfind(':');
  const std::string_view port_text = colon == std::string_view::npos ? text : text.substr(colon + 1);
  uint16_t port = 0;
  if (!parse_port(port_text, true, port)) {
    MUITARE_BUS_ERROR(error, "'%.*s' is not [ADDR:]PORT (PORT 0-65535)", static_cast<int>(text.size()), text.data());
    return false;
  }
  out = sockaddr_in{};
  out.sin_family = AF_INET;
  out.sin_port = htons(port);
  out.sin_addr.s_addr = htonl(INADDR_ANY);
  if (colon == std::string_view::npos) return true;
  return resolve_host(text.substr(0, colon), out.sin_addr, error);
}

bool AllowList::add(in_addr host) {
  if (allows(host) && count_ > 0) return true;
  if (count_ >= kMaxHosts) return false;
  hosts_[count_++] = host;
  return true;
}

bool AllowList::allows(in_addr host) const {
  if (count_ == 0) return true;
  for (size_t i = 0; i < count_; ++i)
    if (hosts_[i].s_addr == host.s_addr) return true;
  return false;
}

bool AllowList::add_hosts(std::string_view list, bus::ErrorText* error) {
  while (!list.empty()) {
    const size_t comma = list.find(',');
    const std::string_view host = list.substr(0, comma);
    in_addr a{};
    if (!resolve_host(host, a, error)) return false;
    if (!add(a)) {
      MUITARE_BUS_ERROR(error, "at most %zu hosts in the allow-list", kMaxHosts);
      return false;
    }
    if (comma == std::string_view::npos) break;
    list.remove_prefix(comma + 1);
  }
  return true;
}

const char* format_address(const sockaddr_in& address, char* buffer, size_t size) {
  char ip[INET_ADDRSTRLEN] = "?";
  inet_ntop(AF_INET, &address.sin_addr, ip, sizeof(ip));
  std::snprintf(buffer, size, "%s:%u", ip, static_cast<unsigned>(ntohs(address.sin_port)));
  return buffer;
}

}  // namespace muitare::canbridge
