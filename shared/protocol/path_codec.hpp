// Paths, server -> agent, one ISO-TP message each: the waypoints an agent follows, in its own frame A_i.
//
// Byte layout (little-endian, floats IEEE-754 binary32):
//   offset size  field
//    0     1     kind            PayloadKind::kPath (0x02)
//    1     1     version         kPathVersion (1)
//    2     1     agent           destination agent's node id, 1..kMaxAgents
//    3     1     flags           PathFlag bits; bits 3..7 reserved 0
//    4     2     session         the agent session the path was planned for (an agent that rebooted
//                                drops it: its frame A_i changed)
//    6     2     waypoint_count  0..kMaxWaypoints (0 with kPathFinal = stop here)
//    8     4     sequence        +1 per path sent to this agent; the agent ignores older ones
//   12   14*n    waypoints       float32 x, y, z (metres, frame A_i), uint16 speed limit in mm/s
//                                (0 = no limit beyond the agent's own)
//   12+14n 4     crc32           CRC-32 (crc32.hpp) of bytes 0 .. 11+14n
#pragma once

#include <cstddef>
#include <cstdint>

#include "shared/core/status.hpp"
#include "shared/protocol/payload_kind.hpp"

namespace muitare::protocol {

inline constexpr uint8_t kPathVersion = 1;
inline constexpr size_t kMaxWaypoints = 128;  // a full path is 1808 bytes, 29 CAN FD frames
inline constexpr size_t kPathHeaderBytes = 12;
inline constexpr size_t kWaypointBytes = 14;
inline constexpr size_t kPathCrcBytes = 4;

constexpr size_t path_bytes(size_t waypoint_count) {
  return kPathHeaderBytes + kWaypointBytes * waypoint_count + kPathCrcBytes;
}
inline constexpr size_t kMaxPathBytes = path_bytes(kMaxWaypoints);

enum PathFlag : uint8_t {
  kPathFinal = 1u << 0,         // nothing follows: stop at the last waypoint
  kPathReturnHome = 1u << 1,    // the path leads back to the start pose
  kPathVerification = 1u << 2,  // a verification path (visit to confirm a candidate map merge)
};
inline constexpr uint8_t kPathFlagsMask = kPathFinal | kPathReturnHome | kPathVerification;

struct Waypoint {
  float x = 0, y = 0, z = 0;     // metres, agent frame A_i
  uint16_t speed_limit_mm_s = 0; // 0 = none
};

struct Path {
  uint8_t agent = 0;
  uint8_t flags = 0;     // PathFlag bits
  uint16_t session = 0;
  uint32_t sequence = 0;
  uint16_t waypoint_count = 0;
  Waypoint waypoints[kMaxWaypoints];
};

// Returns the byte count, or kInvalidArgument (agent, flags, count > kMaxWaypoints, non-finite
// coordinates), kNoSpace (cap too small).
Result<size_t> encode_path(const Path& path, uint8_t* out, size_t cap);

// Validates length, kind, version (kBadVersion), agent, flags, count, finite coordinates, CRC (kBadCrc).
Status decode_path(const uint8_t* data, size_t len, Path& out);

}  // namespace muitare::protocol
