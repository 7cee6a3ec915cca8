// Start poses drawn from the seed: on drivable ground of the largest connected free-space component
// (any floor), inside the world's start region if it has one, clear of obstacles and of each other.
#pragma once

#include "sim/lidar/ray_caster.hpp"
#include "sim/scenario_config.hpp"
#include "sim/world/free_space.hpp"

#include <cstdint>
#include <vector>

namespace muitare::sim {

struct StartPose {
  Eigen::Vector3d ground;  // W, on the surface
  double yaw_rad = 0;
};

// Room to turn on the spot, judged against the world's triangles (not the free-space cells, whose 0.5 m
// downward probes miss a thin wall between cell centres: session 8 drew a start 6 cm from a wall).
struct TurnClearance {
  // The robot's half-diagonal (0.9 x 0.6 m body: 0.54 m, physics VehicleShape) plus a margin: turning on
  // the spot sweeps that disc.
  double radius_m = 0.6;
  // Heights above the ground the body occupies (skids to the top of the body: 0.03-0.5 m); sampled.
  double low_m = 0.08;
  double high_m = 0.5;
  int heights = 4;
  int directions = 64;  // 0.06 m apart at 0.6 m: a 6 cm pole is not missed
  // A hit whose normal is this close to vertical is ground rising (a ramp), not a wall (cos 25 degrees).
  double ground_normal_z = 0.906;
};
TurnClearance turn_clearance_for_default_vehicle();

// True when no wall-like surface lies within clearance.radius_m of the vertical line through `ground`
// (W, on the surface) at the body's heights: horizontal rays in `directions` directions.
bool has_room_to_turn(const RayCaster& caster, const Eigen::Vector3d& ground, const TurnClearance& clearance);

// Throws ScenarioError (field "robots") when the robots cannot be placed. Explicit starts are taken as given.
std::vector<StartPose> choose_start_poses(const World& world, const FreeSpaceGraph& free_space,
                                          const RayCaster& caster, const ScenarioConfig& config, uint64_t seed,
                                          const TurnClearance& clearance = turn_clearance_for_default_vehicle());
// The same, casting against a ray caster of its own built from world.mesh.
std::vector<StartPose> choose_start_poses(const World& world, const FreeSpaceGraph& free_space,
                                          const ScenarioConfig& config, uint64_t seed);

}  // namespace muitare::sim
