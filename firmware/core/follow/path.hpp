// A path from the server as the follower takes it: waypoints of the base in the agent frame A_i.
#pragma once

#include <cstdint>

#include "firmware/config.hpp"

namespace muitare::firmware {

struct Waypoint {
  float x = 0, y = 0;           // metres, agent frame A_i
  float speed_limit_mps = 0;    // on the segment ending here; 0 = no limit beyond the follower's
};

struct PathCommand {
  uint32_t seq = 0;          // server's sequence number; only newer paths replace the current one
  float speed_limit_mps = 0; // 0 = the follower's own limit
  uint16_t count = 0;        // waypoints, 1..kMaxPathWaypoints (a single one: drive to that point)
  Waypoint waypoints[config::kMaxPathWaypoints];
};

// What the follower asks of the drive.
struct VelocityCommand {
  float forward_mps = 0;   // base x
  float yaw_rate_rps = 0;  // counter-clockwise
};

}  // namespace muitare::firmware
