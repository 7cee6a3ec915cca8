// A way round an obstacle that holds the robot (a teammate parked in a corridor, a box the server's map
// does not have): a pure core, obstacle points and the pose in, two side waypoints out.
//
// The robot stands obstacle_m (base origin to the obstacle, along its heading) before it. For lateral
// offsets of 0.8, 1.0 and 1.2 m, nearest first, left before right, the polyline pose -> w1 (beside, just before the
// obstacle) -> w2 (beside, past an assumed 1 m deep obstacle and the robot's length) -> rejoin (a point of
// the path further on) must keep the corridor's half width from every obstacle point. The first such
// offset wins. The robot's far side of the obstacle is not seen, hence the assumed depth.
#pragma once

#include <cstddef>

#include "firmware/core/agent_config.hpp"
#include "firmware/core/follow/path.hpp"
#include "firmware/core/safety/obstacle_memory.hpp"
#include "shared/core/geometry.hpp"

namespace muitare::firmware {

struct DetourPlan {
  bool found = false;
  Waypoint w1, w2;   // agent frame A_i
  float offset_m = 0; // lateral offset taken (left positive)
};

DetourPlan plan_detour(const ObstaclePoint* points, size_t n, const Pose2f& T_A_B, float obstacle_m,
                       const Waypoint& rejoin, const SafetyConfig& cfg);

// True when every point keeps more than `half_width` from the polyline (x[i], y[i]), i < m.
bool polyline_clear(const ObstaclePoint* points, size_t n, const float* x, const float* y, size_t m, float half_width);

}  // namespace muitare::firmware
