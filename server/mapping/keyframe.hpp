// A keyframe as the server holds it once reassembled from the agent's chunks.
// Frames: points are in the keyframe's sensor frame S; T_A_S places the sensor in the agent's own
// odometry frame A_i (origin at its unknown start pose). Nothing here knows the world frame.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace muitare::server {

using AgentId = uint8_t;  // CAN node id, 1..N (0 is the server)

struct Keyframe {
  AgentId agent = 0;
  uint32_t id = 0;             // per agent, increasing; a reboot restarts the agent's session
  uint32_t session = 0;        // bumps when the agent reboots (new odometry origin A_i)
  double stamp_s = 0;          // agent clock, seconds
  Eigen::Isometry3d T_A_S = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3f> points_S;  // downsampled points, sensor frame, metres
};

}  // namespace muitare::server
