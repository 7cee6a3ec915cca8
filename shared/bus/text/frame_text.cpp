#include "shared/bus/text/frame_text.hpp"

#include <cinttypes>
#include <cstdio>
#include <cstring>

namespace muitare::bus {
namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

constexpr char kHex[] = "0123456789ABCDEF";

#define SHOWN(t) static_cast<int>((t).size() > 80 ? 80 : (t).size()), (t).data()

}  // namespace

Status parse_frame_text(std::string_view text, can::Frame& out, ErrorText* error) {
  const size_t hash = text.find('#');
  if (hash == std::string_view::npos) {
    MUITARE_BUS_ERROR(error, "frame '%.*s' has no '#': expected ID#DATA, ID#R or ID##FLAGSDATA", SHOWN(text));
    return Status::kInvalidArgument;
  }
  if (hash != 3 && hash != 8) {
    MUITARE_BUS_ERROR(error, "frame '%.*s': the identifier must be 3 hex digits (11-bit) or 8 (29-bit), got %zu",
                      SHOWN(text), hash);
    return Status::kInvalidArgument;
  }
  uint32_t id = 0;
  for (size_t i = 0; i < hash; ++i) {
    const int v = hex_value(text[i]);
    if (v < 0) {
      MUITARE_BUS_ERROR(error, "frame '%.*s': '%c' in the identifier is not a hex digit", SHOWN(text), text[i]);
      return Status::kInvalidArgument;
    }
    id = (id << 4) | static_cast<uint32_t>(v);
  }
  can::Frame f{};
  if (hash == 3) {
    if (id > CAN_SFF_MASK) {
      MUITARE_BUS_ERROR(error, "frame '%.*s': 11-bit identifier %03X is above 7FF", SHOWN(text), id);
      return Status::kInvalidArgument;
    }
    f.can_id = id;
  } else {
    if (id > CAN_EFF_MASK) {
      MUITARE_BUS_ERROR(error, "frame '%.*s': 29-bit identifier %08X is above 1FFFFFFF", SHOWN(text), id);
      return Status::kInvalidArgument;
    }
    f.can_id = id | CAN_EFF_FLAG;
  }
  std::string_view rest = text.substr(hash + 1);
  size_t max_len = CAN_MAX_DLEN;
  bool fd = false;
  if (!rest.empty() && (rest[0] == 'R' || rest[0] == 'r')) {
    f.can_id |= CAN_RTR_FLAG;
    if (rest.size() > 2) {
      MUITARE_BUS_ERROR(error, "frame '%.*s': a remote frame takes at most one length digit after R", SHOWN(text));
      return Status::kInvalidArgument;
    }
    if (rest.size() == 2) {
      const int v = hex_value(rest[1]);
      if (v < 0 || v > CAN_MAX_DLEN) {
        MUITARE_BUS_ERROR(error, "frame '%.*s': remote frame length must be 0..8", SHOWN(text));
        return Status::kInvalidArgument;
      }
      f.len = static_cast<uint8_t>(v);
    }
    out = f;
    return Status::kOk;
  }
  if (!rest.empty() && rest[0] == '#') {
    fd = true;
    max_len = CANFD_MAX_DLEN;
    if (rest.size() < 2 || hex_value(rest[1]) < 0) {
      MUITARE_BUS_ERROR(error, "frame '%.*s': '##' must be followed by one hex digit of FD flags (e.g. 1 = BRS)",
                        SHOWN(text));
      return Status::kInvalidArgument;
    }
    const int flags = hex_value(rest[1]);
    if ((flags & ~(CANFD_BRS | CANFD_ESI | CANFD_FDF)) != 0) {
      MUITARE_BUS_ERROR(error, "frame '%.*s': FD flags digit %c has bits CAN FD does not define (1 = BRS, 2 = ESI)",
                        SHOWN(text), rest[1]);
      return Status::kInvalidArgument;
    }
    f.flags = static_cast<uint8_t>((flags & (CANFD_BRS | CANFD_ESI)) | CANFD_FDF);
    rest = rest.substr(2);
  }
  size_t len = 0;
  size_t i = 0;
  while (i < rest.size()) {
    if (rest[i] == '.') {
      ++i;
      continue;
    }
    const int hi = hex_value(rest[i]);
    if (hi < 0) {
      MUITARE_BUS_ERROR(error, "frame '%.*s': '%c' in the data is not a hex digit", SHOWN(text), rest[i]);
      return Status::kInvalidArgument;
    }
    if (i + 1 >= rest.size() || hex_value(rest[i + 1]) < 0) {
      MUITARE_BUS_ERROR(error, "frame '%.*s': data bytes need two hex digits each", SHOWN(text));
      return Status::kInvalidArgument;
    }
    if (len == max_len) {
      MUITARE_BUS_ERROR(error, "frame '%.*s': more than %zu data bytes for a %s frame", SHOWN(text), max_len,
                        fd ? "CAN FD" : "classic CAN");
      return Status::kInvalidArgument;
    }
    f.data[len++] = static_cast<uint8_t>((hi << 4) | hex_value(rest[i + 1]));
    i += 2;
  }
  f.len = fd ? can::fd_round_up(len) : static_cast<uint8_t>(len);
  out = f;
  return Status::kOk;
}

size_t format_frame_text(const can::Frame& frame, char* buf, size_t size) {
  char tmp[kFrameTextMax];
  size_t n = 0;
  const uint32_t id = frame.can_id;
  if ((id & CAN_EFF_FLAG) != 0 || (id & CAN_ERR_FLAG) != 0) {
    const uint32_t shown = (id & CAN_ERR_FLAG) != 0 ? (id & (CAN_ERR_MASK | CAN_ERR_FLAG)) : (id & CAN_EFF_MASK);
    for (int s = 28; s >= 0; s -= 4) tmp[n++] = kHex[(shown >> s) & 0xF];
  } else {
    const uint32_t shown = id & CAN_SFF_MASK;
    for (int s = 8; s >= 0; s -= 4) tmp[n++] = kHex[(shown >> s) & 0xF];
  }
  tmp[n++] = '#';
  const bool fd = can::is_fd(frame);
  const size_t len = frame.len > (fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN) ? (fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN) : frame.len;
  if (!fd && (id & CAN_RTR_FLAG) != 0) {
    tmp[n++] = 'R';
    if (len > 0) tmp[n++] = kHex[len];
  } else {
    if (fd) {
      tmp[n++] = '#';
      tmp[n++] = kHex[frame.flags & (CANFD_BRS | CANFD_ESI)];  // '##' already says FD
    }
    for (size_t i = 0; i < len; ++i) {
      tmp[n++] = kHex[frame.data[i] >> 4];
      tmp[n++] = kHex[frame.data[i] & 0xF];
    }
  }
  tmp[n] = '\0';
  if (size > 0) {
    const size_t copy = n < size ? n : size - 1;
    std::memcpy(buf, tmp, copy);
    buf[copy] = '\0';
  }
  return n;
}

size_t format_log_line(TimeUs time_us, const char* iface, const can::Frame& frame, char* buf, size_t size) {
  char text[kFrameTextMax];
  format_frame_text(frame, text, sizeof(text));
  const int n = std::snprintf(buf, size, "(%010" PRIu64 ".%06" PRIu64 ") %s %s", time_us / 1000000u,
                              time_us % 1000000u, iface, text);
  return n < 0 ? 0 : static_cast<size_t>(n);
}

Status parse_log_line(std::string_view line, TimeUs& time_us, char* iface, size_t iface_size, can::Frame& frame,
                      ErrorText* error) {
  if (line.empty() || line[0] != '(') {
    MUITARE_BUS_ERROR(error, "log line '%.*s' does not start with '(sec.usec)'", SHOWN(line));
    return Status::kMalformed;
  }
  const size_t close = line.find(')');
  const size_t dot = line.find('.');
  if (close == std::string_view::npos || dot == std::string_view::npos || dot > close || close - dot != 7) {
    MUITARE_BUS_ERROR(error, "log line '%.*s': timestamp must be (seconds.microseconds) with 6 digits", SHOWN(line));
    return Status::kMalformed;
  }
  uint64_t sec = 0, usec = 0;
  for (size_t i = 1; i < dot; ++i) {
    if (line[i] < '0' || line[i] > '9' || sec > 1000000000000ull) {
      MUITARE_BUS_ERROR(error, "log line '%.*s': bad seconds", SHOWN(line));
      return Status::kMalformed;
    }
    sec = sec * 10 + static_cast<uint64_t>(line[i] - '0');
  }
  for (size_t i = dot + 1; i < close; ++i) {
    if (line[i] < '0' || line[i] > '9') {
      MUITARE_BUS_ERROR(error, "log line '%.*s': bad microseconds", SHOWN(line));
      return Status::kMalformed;
    }
    usec = usec * 10 + static_cast<uint64_t>(line[i] - '0');
  }
  std::string_view rest = line.substr(close + 1);
  if (rest.empty() || rest[0] != ' ') {
    MUITARE_BUS_ERROR(error, "log line '%.*s': expected ' iface frame' after the time", SHOWN(line));
    return Status::kMalformed;
  }
  rest = rest.substr(1);
  const size_t sp = rest.find(' ');
  if (sp == 0 || sp == std::string_view::npos || sp + 1 > iface_size) {
    MUITARE_BUS_ERROR(error, "log line '%.*s': expected an interface name and a frame", SHOWN(line));
    return Status::kMalformed;
  }
  std::memcpy(iface, rest.data(), sp);
  iface[sp] = '\0';
  std::string_view frame_text = rest.substr(sp + 1);
  const size_t end = frame_text.find_first_of(" \t\r\n");
  if (end != std::string_view::npos) frame_text = frame_text.substr(0, end);
  const Status s = parse_frame_text(frame_text, frame, error);
  if (s != Status::kOk) return s;
  time_us = sec * 1000000u + usec;
  return Status::kOk;
}

}  // namespace muitare::bus
