// A triangle soup: the static geometry of a world, shared by ODE (collisions) and the ray caster (lidar,
// free-space analysis). Triangles are wound counter-clockwise seen from outside (ODE backface rules).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <vector>

namespace muitare::sim {

struct Aabb {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(1e300);
  Eigen::Vector3d max = Eigen::Vector3d::Constant(-1e300);
  void extend(const Eigen::Vector3d& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  bool empty() const { return (max.array() < min.array()).any(); }
  Eigen::Vector3d size() const { return max - min; }
};

class TriangleMesh {
 public:
  // Vertices as floats: OPCODE and Embree both compute in single precision.
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::array<uint32_t, 3>> triangles;

  uint32_t add_vertex(const Eigen::Vector3d& p);
  void add_triangle(uint32_t a, uint32_t b, uint32_t c) { triangles.push_back({a, b, c}); }
  // Quad a-b-c-d, counter-clockwise seen from the side the normal points to.
  void add_quad(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                const Eigen::Vector3d& d);
  // Closed box, all 6 faces outward; yaw_rad rotates it about its vertical centre line.
  void add_box(const Eigen::Vector3d& centre, const Eigen::Vector3d& half_extent, double yaw_rad = 0.0);
  // Axis-aligned box from corners.
  void add_box_minmax(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);
  // Closed wedge (ramp) over the rectangle [x0,x1] x [y0,y1]: bottom at z_bottom, top surface rising
  // linearly from z_low at x0 to z_high at x1 (axis = 0) or at y0 -> y1 (axis = 1).
  void add_ramp(double x0, double x1, double y0, double y1, double z_bottom, double z_low, double z_high,
                int axis);
  // Terrain sheet from a regular height grid (nx x ny samples, spacing `cell`, origin at (x0, y0)).
  void add_height_grid(double x0, double y0, double cell, int nx, int ny, const std::vector<double>& z);
  void append(const TriangleMesh& other);

  Aabb bounds() const;
  // Indices of triangles with zero area or non-finite vertices.
  size_t count_degenerate() const;
};

}  // namespace muitare::sim
