#include "shared/protocol/path_codec.hpp"

#include <cmath>

#include "shared/protocol/crc32.hpp"
#include "shared/protocol/ids.hpp"
#include "shared/protocol/wire.hpp"

namespace muitare::protocol {
namespace {

bool valid_waypoint(const Waypoint& w) {
  return std::isfinite(w.x) && std::isfinite(w.y) && std::isfinite(w.z);
}

}  // namespace

Result<size_t> encode_path(const Path& path, uint8_t* out, size_t cap) {
  if (!is_agent(path.agent) || (path.flags & ~kPathFlagsMask) != 0 || path.waypoint_count > kMaxWaypoints)
    return Status::kInvalidArgument;
  for (size_t i = 0; i < path.waypoint_count; ++i)
    if (!valid_waypoint(path.waypoints[i])) return Status::kInvalidArgument;
  const size_t total = path_bytes(path.waypoint_count);
  if (out == nullptr || cap < total) return Status::kNoSpace;
  out[0] = static_cast<uint8_t>(PayloadKind::kPath);
  out[1] = kPathVersion;
  out[2] = path.agent;
  out[3] = path.flags;
  wire::put_u16(out + 4, path.session);
  wire::put_u16(out + 6, path.waypoint_count);
  wire::put_u32(out + 8, path.sequence);
  uint8_t* p = out + kPathHeaderBytes;
  for (size_t i = 0; i < path.waypoint_count; ++i, p += kWaypointBytes) {
    const Waypoint& w = path.waypoints[i];
    wire::put_f32(p + 0, w.x);
    wire::put_f32(p + 4, w.y);
    wire::put_f32(p + 8, w.z);
    wire::put_u16(p + 12, w.speed_limit_mm_s);
  }
  wire::put_u32(p, crc32(out, total - kPathCrcBytes));
  return total;
}

Status decode_path(const uint8_t* data, size_t len, Path& out) {
  if (data == nullptr || len < path_bytes(0)) return Status::kMalformed;
  if (data[0] != static_cast<uint8_t>(PayloadKind::kPath)) return Status::kMalformed;
  if (data[1] != kPathVersion) return Status::kBadVersion;
  const size_t n = wire::get_u16(data + 6);
  if (n > kMaxWaypoints || len != path_bytes(n)) return Status::kMalformed;
  if (wire::get_u32(data + len - kPathCrcBytes) != crc32(data, len - kPathCrcBytes)) return Status::kBadCrc;
  if (!is_agent(data[2]) || (data[3] & ~kPathFlagsMask) != 0) return Status::kMalformed;
  // Validate every waypoint before writing any, so `out` is untouched on failure.
  const uint8_t* const first = data + kPathHeaderBytes;
  const auto waypoint_at = [first](size_t i) {
    const uint8_t* p = first + kWaypointBytes * i;
    return Waypoint{wire::get_f32(p + 0), wire::get_f32(p + 4), wire::get_f32(p + 8), wire::get_u16(p + 12)};
  };
  for (size_t i = 0; i < n; ++i)
    if (!valid_waypoint(waypoint_at(i))) return Status::kMalformed;
  for (size_t i = 0; i < n; ++i) out.waypoints[i] = waypoint_at(i);
  out.agent = data[2];
  out.flags = data[3];
  out.session = wire::get_u16(data + 4);
  out.sequence = wire::get_u32(data + 8);
  out.waypoint_count = static_cast<uint16_t>(n);
  return Status::kOk;
}

}  // namespace muitare::protocol
