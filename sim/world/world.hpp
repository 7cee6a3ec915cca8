// A bounded static world: its geometry, its bounding box and what the generator knows about it.
#pragma once

#include "sim/world/triangle_mesh.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace muitare::sim {

// A driveable ramp's centre line, bottom to top (world frame W). Tests drive along these.
struct Ramp {
  Eigen::Vector3d bottom;
  Eigen::Vector3d top;
  int from_floor = 0;
  int to_floor = 1;
};

struct World {
  std::string name;
  TriangleMesh mesh;                  // frame W, z up, metres
  Aabb bounds;                        // the bounded space (explored volume and pictures live in it)
  std::vector<double> floor_levels;   // z of each floor's driving surface (one entry for single-level)
  std::vector<Ramp> ramps;            // ramps between floors (garage)
  // A point on the ground robots drive on (generators know one); picks the free-space component robots
  // start in, so that roofs never count as the robots' free space.
  std::optional<Eigen::Vector3d> ground_hint;
  // Start poses are drawn from walkable ground inside this rectangle (x0, y0, x1, y1); empty = anywhere.
  Eigen::Vector4d start_region = Eigen::Vector4d::Zero();
  bool has_start_region() const { return start_region[2] > start_region[0] && start_region[3] > start_region[1]; }
};

}  // namespace muitare::sim
