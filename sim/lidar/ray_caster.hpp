// Closest-hit ray casting against a world's static triangles, through Embree 3 (its own BVH; queries are
// thread-safe). ODE keeps the dynamics; rays never go through ODE (measured: see docs/sim.md).
#pragma once

#include "sim/world/triangle_mesh.hpp"

#include <Eigen/Core>

#include <memory>

namespace muitare::sim {

struct RayHit {
  bool hit = false;
  float distance = 0;        // metres along the unit direction
  Eigen::Vector3f normal;    // geometric normal of the triangle (unit), as wound (outward for closed solids)
};

class RayCaster {
 public:
  // Keeps no reference to `mesh` (Embree copies the buffers). Throws std::runtime_error if Embree fails.
  explicit RayCaster(const TriangleMesh& mesh);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  // direction must be unit length; hits in (t_min, t_max] only.
  RayHit cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t_min,
              float t_max) const;
  // Distances only for a batch of rays sharing one origin (a lidar column); distance < 0 = no hit.
  void cast_distances(const Eigen::Vector3f& origin, const Eigen::Vector3f* directions, int count,
                      float t_min, float t_max, float* distances) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace muitare::sim
