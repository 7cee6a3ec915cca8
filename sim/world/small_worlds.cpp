// Small test worlds that a robot team explores in one or two simulated minutes.
#include "sim/world/world_factory.hpp"

#include <random>

namespace muitare::sim {
namespace {

constexpr double kWallHeight = 2.5;
constexpr double kWallThickness = 0.2;
constexpr double kDoorWidth = 1.8;

void add_floor(TriangleMesh& mesh, double x0, double y0, double x1, double y1) {
  mesh.add_box_minmax({x0 - 1, y0 - 1, -0.5}, {x1 + 1, y1 + 1, 0.0});
}

// A straight wall along x (axis 0) or y (axis 1) at `at`, from `from` to `to`, with one door at door_c.
void add_wall_with_door(TriangleMesh& mesh, int axis, double at, double from, double to, double door_c) {
  const double h = kWallThickness / 2;
  const double a = door_c - kDoorWidth / 2, b = door_c + kDoorWidth / 2;
  auto segment = [&](double s0, double s1) {
    if (s1 - s0 < 0.05) return;
    if (axis == 0)
      mesh.add_box_minmax({s0, at - h, 0.0}, {s1, at + h, kWallHeight});
    else
      mesh.add_box_minmax({at - h, s0, 0.0}, {at + h, s1, kWallHeight});
  };
  segment(from, a);
  segment(b, to);
}

}  // namespace

void add_boundary_walls(TriangleMesh& mesh, double x0, double y0, double x1, double y1, double z0,
                        double height, double t) {
  mesh.add_box_minmax({x0 - t, y0 - t, z0}, {x1 + t, y0, z0 + height});
  mesh.add_box_minmax({x0 - t, y1, z0}, {x1 + t, y1 + t, z0 + height});
  mesh.add_box_minmax({x0 - t, y0, z0}, {x0, y1, z0 + height});
  mesh.add_box_minmax({x1, y0, z0}, {x1 + t, y1, z0 + height});
}

// Six rooms (3 x 2) of 10 m x 10 m, doors placed by the seed.
World make_rooms_world(uint64_t seed) {
  World w;
  w.name = "rooms";
  std::mt19937_64 rng(seed ^ 0x726f6f6dULL);
  std::uniform_real_distribution<double> door(2.0, 8.0);
  const double X = 30, Y = 20;
  add_floor(w.mesh, 0, 0, X, Y);
  add_boundary_walls(w.mesh, 0, 0, X, Y, 0.0, kWallHeight, kWallThickness);
  for (int i = 1; i <= 2; ++i)  // walls x = 10, 20, each with a door in both rows
    for (int row = 0; row < 2; ++row)
      add_wall_with_door(w.mesh, 1, 10.0 * i, row * 10.0, row * 10.0 + 10.0, row * 10.0 + door(rng));
  for (int col = 0; col < 3; ++col)  // wall y = 10 with a door in each column
    add_wall_with_door(w.mesh, 0, 10.0, col * 10.0 + (col ? kWallThickness / 2 : 0.0),
                       col * 10.0 + 10.0 - (col < 2 ? kWallThickness / 2 : 0.0), col * 10.0 + door(rng));
  // A few crates, seeded.
  std::uniform_real_distribution<double> ux(1.5, 8.5);
  for (int r = 0; r < 6; ++r) {
    const double cx = (r % 3) * 10.0 + ux(rng), cy = (r / 3) * 10.0 + ux(rng);
    w.mesh.add_box({cx, cy, 0.4}, {0.4, 0.4, 0.4}, 0.0);
  }
  w.bounds.min = {0, 0, -0.5};
  w.bounds.max = {X, Y, kWallHeight + 1.0};
  w.floor_levels = {0.0};
  w.ground_hint = Eigen::Vector3d(5.0, 9.0, 0.0);
  return w;
}

// A corridor loop (4 m wide) around a solid block, with seeded obstacles that never close the corridor.
World make_loop_world(uint64_t seed) {
  World w;
  w.name = "loop";
  std::mt19937_64 rng(seed ^ 0x6c6f6f70ULL);
  const double X = 40, Y = 30, c = 4;
  add_floor(w.mesh, 0, 0, X, Y);
  add_boundary_walls(w.mesh, 0, 0, X, Y, 0.0, kWallHeight, kWallThickness);
  w.mesh.add_box_minmax({c, c, 0.0}, {X - c, Y - c, kWallHeight});
  // Obstacles hug one side of the corridor, leaving at least 2.6 m free.
  std::uniform_real_distribution<double> along(0.15, 0.85);
  std::bernoulli_distribution side(0.5);
  for (int i = 0; i < 8; ++i) {
    const double s = along(rng);
    const double depth = 1.2;
    switch (i % 4) {
      case 0: {  // south corridor, obstacle against y=0 or y=c
        const double x = c + s * (X - 2 * c), y = side(rng) ? depth / 2 : c - depth / 2;
        w.mesh.add_box({x, y, 0.5}, {0.6, depth / 2, 0.5});
        break;
      }
      case 1: {
        const double x = c + s * (X - 2 * c), y = side(rng) ? Y - depth / 2 : Y - c + depth / 2;
        w.mesh.add_box({x, y, 0.5}, {0.6, depth / 2, 0.5});
        break;
      }
      case 2: {
        const double y = c + s * (Y - 2 * c), x = side(rng) ? depth / 2 : c - depth / 2;
        w.mesh.add_box({x, y, 0.5}, {depth / 2, 0.6, 0.5});
        break;
      }
      default: {
        const double y = c + s * (Y - 2 * c), x = side(rng) ? X - depth / 2 : X - c + depth / 2;
        w.mesh.add_box({x, y, 0.5}, {depth / 2, 0.6, 0.5});
      }
    }
  }
  w.bounds.min = {0, 0, -0.5};
  w.bounds.max = {X, Y, kWallHeight + 1.0};
  w.floor_levels = {0.0};
  w.ground_hint = Eigen::Vector3d(2.0, c / 2, 0.0);
  return w;
}

}  // namespace muitare::sim
