// Start poses drawn from the seed: on drivable ground of the largest connected free-space component
// (any floor), inside the world's start region if it has one, clear of obstacles and of each other.
#pragma once

#include "sim/scenario_config.hpp"
#include "sim/world/free_space.hpp"

#include <cstdint>
#include <vector>

namespace muitare::sim {

struct StartPose {
  Eigen::Vector3d ground;  // W, on the surface
  double yaw_rad = 0;
};

// Throws ScenarioError (field "robots") when the robots cannot be placed.
std::vector<StartPose> choose_start_poses(const World& world, const FreeSpaceGraph& free_space,
                                          const ScenarioConfig& config, uint64_t seed);

}  // namespace muitare::sim
