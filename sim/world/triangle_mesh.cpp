#include "sim/world/triangle_mesh.hpp"

#include <cmath>

namespace muitare::sim {

uint32_t TriangleMesh::add_vertex(const Eigen::Vector3d& p) {
  vertices.push_back(p.cast<float>());
  return static_cast<uint32_t>(vertices.size() - 1);
}

void TriangleMesh::add_quad(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                            const Eigen::Vector3d& d) {
  const uint32_t ia = add_vertex(a), ib = add_vertex(b), ic = add_vertex(c), id = add_vertex(d);
  add_triangle(ia, ib, ic);
  add_triangle(ia, ic, id);
}

void TriangleMesh::add_box(const Eigen::Vector3d& centre, const Eigen::Vector3d& h, double yaw_rad) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  auto corner = [&](double sx, double sy, double sz) {
    return Eigen::Vector3d(centre + R * Eigen::Vector3d(sx * h.x(), sy * h.y(), sz * h.z()));
  };
  const Eigen::Vector3d p000 = corner(-1, -1, -1), p100 = corner(1, -1, -1), p110 = corner(1, 1, -1),
                        p010 = corner(-1, 1, -1), p001 = corner(-1, -1, 1), p101 = corner(1, -1, 1),
                        p111 = corner(1, 1, 1), p011 = corner(-1, 1, 1);
  add_quad(p001, p101, p111, p011);  // top (+z)
  add_quad(p000, p010, p110, p100);  // bottom (-z)
  add_quad(p000, p100, p101, p001);  // -y
  add_quad(p110, p010, p011, p111);  // +y
  add_quad(p100, p110, p111, p101);  // +x
  add_quad(p010, p000, p001, p011);  // -x
}

void TriangleMesh::add_box_minmax(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  add_box((lo + hi) * 0.5, (hi - lo) * 0.5, 0.0);
}

void TriangleMesh::add_ramp(double x0, double x1, double y0, double y1, double zb, double zl, double zh,
                            int axis) {
  // Corner heights of the top surface.
  double z00, z10, z11, z01;  // (x0,y0) (x1,y0) (x1,y1) (x0,y1)
  if (axis == 0) {
    z00 = zl; z01 = zl; z10 = zh; z11 = zh;
  } else {
    z00 = zl; z10 = zl; z01 = zh; z11 = zh;
  }
  using V = Eigen::Vector3d;
  const V b00(x0, y0, zb), b10(x1, y0, zb), b11(x1, y1, zb), b01(x0, y1, zb);
  const V t00(x0, y0, z00), t10(x1, y0, z10), t11(x1, y1, z11), t01(x0, y1, z01);
  add_quad(t00, t10, t11, t01);  // top
  add_quad(b00, b01, b11, b10);  // bottom
  add_quad(b00, b10, t10, t00);  // -y side
  add_quad(b11, b01, t01, t11);  // +y side
  add_quad(b10, b11, t11, t10);  // +x
  add_quad(b01, b00, t00, t01);  // -x
}

void TriangleMesh::add_height_grid(double x0, double y0, double cell, int nx, int ny,
                                   const std::vector<double>& z) {
  const uint32_t base = static_cast<uint32_t>(vertices.size());
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) add_vertex({x0 + i * cell, y0 + j * cell, z[j * nx + i]});
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const uint32_t a = base + j * nx + i, b = a + 1, c = a + nx + 1, d = a + nx;
      add_triangle(a, b, c);
      add_triangle(a, c, d);
    }
}

void TriangleMesh::append(const TriangleMesh& other) {
  const uint32_t base = static_cast<uint32_t>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  for (const auto& t : other.triangles) triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

Aabb TriangleMesh::bounds() const {
  Aabb box;
  for (const auto& v : vertices) box.extend(v.cast<double>());
  return box;
}

size_t TriangleMesh::count_degenerate() const {
  size_t n = 0;
  for (const auto& t : triangles) {
    if (t[0] >= vertices.size() || t[1] >= vertices.size() || t[2] >= vertices.size()) {
      ++n;
      continue;
    }
    const Eigen::Vector3f a = vertices[t[0]], b = vertices[t[1]], c = vertices[t[2]];
    if (!a.allFinite() || !b.allFinite() || !c.allFinite() || (b - a).cross(c - a).norm() < 1e-9f) ++n;
  }
  return n;
}

}  // namespace muitare::sim
