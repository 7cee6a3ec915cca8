#include "shared/bus/address.hpp"

#include <cstring>

namespace muitare::bus {
namespace {

constexpr size_t kIfNameMax = 15;  // IFNAMSIZ (16) minus the NUL

bool name_char_ok(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-' || c == '.';
}

struct Scheme {
  std::string_view prefix;
  BusKind kind;
};
constexpr Scheme kSchemes[] = {
    {"socketcan:", BusKind::kSocketCan},
    {"bus:", BusKind::kUserspace},
    {"mem:", BusKind::kMem},
};

}  // namespace

const char* to_string(BusKind kind) {
  switch (kind) {
    case BusKind::kSocketCan: return "socketcan";
    case BusKind::kUserspace: return "bus";
    case BusKind::kMem: return "mem";
  }
  return "?";
}

const char* iface_label(const BusAddress& address) {
  if (address.name[0] == '\0') return to_string(address.kind);
  return address.name;
}

Status parse_bus_address(std::string_view text, BusAddress& out, ErrorText* error) {
  const Scheme* scheme = nullptr;
  for (const Scheme& s : kSchemes) {
    if (text.substr(0, s.prefix.size()) == s.prefix) scheme = &s;
  }
  if (scheme == nullptr) {
    MUITARE_BUS_ERROR(error,
                      "bus address '%.*s' has no known scheme: expected socketcan:IFNAME, bus:NAME or mem:",
                      static_cast<int>(text.size() > 80 ? 80 : text.size()), text.data());
    return Status::kInvalidArgument;
  }
  std::string_view name = text.substr(scheme->prefix.size());
  const size_t limit = scheme->kind == BusKind::kSocketCan ? kIfNameMax : BusAddress::kMaxName;
  if (name.empty() && scheme->kind != BusKind::kMem) {
    MUITARE_BUS_ERROR(error, "bus address '%.*s' needs a name after '%.*s'", static_cast<int>(text.size()),
                      text.data(), static_cast<int>(scheme->prefix.size()), scheme->prefix.data());
    return Status::kInvalidArgument;
  }
  if (name.size() > limit) {
    MUITARE_BUS_ERROR(error, "%s name is %zu characters long, at most %zu allowed", to_string(scheme->kind),
                      name.size(), limit);
    return Status::kInvalidArgument;
  }
  for (size_t i = 0; i < name.size(); ++i) {
    if (!name_char_ok(name[i])) {
      const unsigned char c = static_cast<unsigned char>(name[i]);
      MUITARE_BUS_ERROR(error, "%s name has a character 0x%02x at position %zu (allowed: A-Z a-z 0-9 _ - .)",
                        to_string(scheme->kind), c, i);
      return Status::kInvalidArgument;
    }
  }
  if (name == "." || name == "..") {
    MUITARE_BUS_ERROR(error, "'%.*s' is not a usable name", static_cast<int>(name.size()), name.data());
    return Status::kInvalidArgument;
  }
  out = BusAddress{};
  out.kind = scheme->kind;
  std::memcpy(out.name, name.data(), name.size());
  out.name[name.size()] = '\0';
  return Status::kOk;
}

}  // namespace muitare::bus
