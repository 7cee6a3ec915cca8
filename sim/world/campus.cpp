// The campus: uneven terrain with gentle slopes (sum of seeded Gaussian bumps and a tilt), buildings of
// varied footprints (rectangles and L shapes, 8-30 m tall), free-standing walls, trees, and open squares
// kept free. Every obstacle keeps a clearance from every other, so the free ground stays connected and
// gaps between walls and buildings make narrow passages. 340 m x 340 m at scale 1.
#include "sim/scenario_config.hpp"
#include "sim/world/world_factory.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace muitare::sim {
namespace {

struct Rect {
  double x0, y0, x1, y1;
  bool overlaps(const Rect& o, double margin) const {
    return x0 - margin < o.x1 && o.x0 < x1 + margin && y0 - margin < o.y1 && o.y0 < y1 + margin;
  }
};

struct Bump {
  double x, y, sigma, amplitude;
};

class Terrain {
 public:
  Terrain(std::mt19937_64& rng, double L) {
    std::uniform_real_distribution<double> u(0, 1);
    tilt_x_ = (u(rng) - 0.5) * 0.04;
    tilt_y_ = (u(rng) - 0.5) * 0.04;
    const int n = 10;
    for (int i = 0; i < n; ++i) {
      const double sigma = L * (0.06 + 0.12 * u(rng));
      // Peak slope of a Gaussian bump is about 0.61 * A / sigma: keep it under ~10 degrees.
      const double amp = sigma * 0.25 * (u(rng) * 2 - 1);
      bumps_.push_back({u(rng) * L, u(rng) * L, sigma, amp});
    }
  }
  double height(double x, double y) const {
    double z = tilt_x_ * x + tilt_y_ * y;
    for (const auto& b : bumps_) {
      const double dx = x - b.x, dy = y - b.y;
      z += b.amplitude * std::exp(-(dx * dx + dy * dy) / (2 * b.sigma * b.sigma));
    }
    return z;
  }

 private:
  double tilt_x_ = 0, tilt_y_ = 0;
  std::vector<Bump> bumps_;
};

}  // namespace

World make_campus_world(uint64_t seed, double s) {
  if (!(s >= 0.05 && s <= 4.0)) throw ScenarioError("scenario field 'size_scale': the campus needs 0.05..4");
  World w;
  w.name = "campus";
  std::mt19937_64 rng(seed ^ 0x63616d707573ULL);
  std::uniform_real_distribution<double> u(0, 1);
  const double L = 340.0 * s;
  const Terrain terrain(rng, L);

  // Terrain sheet.
  const double cell = std::clamp(L / 170.0, 0.5, 2.0);
  const int n = static_cast<int>(std::ceil(L / cell)) + 1;
  std::vector<double> z(static_cast<size_t>(n) * n);
  double zmin = 1e300, zmax = -1e300;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      z[j * n + i] = terrain.height(i * cell, j * cell);
      zmin = std::min(zmin, z[j * n + i]);
      zmax = std::max(zmax, z[j * n + i]);
    }
  w.mesh.add_height_grid(0, 0, cell, n, n, z);
  auto ground_range = [&](const Rect& r, double& lo, double& hi) {
    lo = 1e300;
    hi = -1e300;
    for (double x = r.x0; x <= r.x1 + 1e-9; x += std::min(cell, (r.x1 - r.x0) / 2))
      for (double y = r.y0; y <= r.y1 + 1e-9; y += std::min(cell, (r.y1 - r.y0) / 2)) {
        lo = std::min(lo, terrain.height(x, y));
        hi = std::max(hi, terrain.height(x, y));
      }
  };
  auto add_block = [&](const Rect& r, double height) {
    double lo, hi;
    ground_range(r, lo, hi);
    w.mesh.add_box_minmax({r.x0, r.y0, lo - 1.0}, {r.x1, r.y1, hi + height});
    zmax = std::max(zmax, hi + height);
  };

  const double clearance = 1.8;                   // narrowest passage between obstacles
  const double building_gap = std::max(4.0, 0.02 * L);  // between buildings (paths)
  const double edge = std::max(3.0, 0.02 * L);
  std::vector<Rect> obstacles;
  std::vector<std::pair<Eigen::Vector2d, double>> squares;  // open squares kept free
  const int n_squares = std::max(1, static_cast<int>(std::round(3 * s * s)) + 1);
  for (int i = 0; i < n_squares; ++i)
    squares.push_back({{edge + u(rng) * (L - 2 * edge), edge + u(rng) * (L - 2 * edge)}, 0.07 * L});
  auto in_square = [&](const Rect& r) {
    for (const auto& [c, rad] : squares) {
      const double dx = std::max({r.x0 - c.x(), 0.0, c.x() - r.x1}), dy = std::max({r.y0 - c.y(), 0.0, c.y() - r.y1});
      if (dx * dx + dy * dy < rad * rad) return true;
    }
    return false;
  };
  auto fits = [&](const Rect& r, double margin) {
    if (r.x0 < edge || r.y0 < edge || r.x1 > L - edge || r.y1 > L - edge) return false;
    if (in_square(r)) return false;
    for (const auto& o : obstacles)
      if (r.overlaps(o, margin)) return false;
    return true;
  };

  // Buildings: rectangles or L shapes (two overlapping rectangles count as one obstacle each but are
  // checked against the others only).
  const int n_buildings = std::max(2, static_cast<int>(std::round(60 * s * s)));
  const double bmin = std::max(4.0, 0.03 * L), bmax = std::max(8.0, 0.13 * L);
  for (int i = 0, tries = 0; i < n_buildings && tries < 4000; ++tries) {
    const double wx = bmin + u(rng) * (bmax - bmin), wy = bmin + u(rng) * (bmax - bmin);
    const double x0 = u(rng) * L, y0 = u(rng) * L;
    const Rect a{x0, y0, x0 + wx, y0 + wy};
    if (!fits(a, building_gap)) continue;
    const double height = 8.0 + u(rng) * 22.0;
    const double hs = std::min(1.0, s * 3);  // small patches get lower buildings
    std::vector<Rect> parts{a};
    if (u(rng) < 0.4) {  // L shape: a wing along one side
      const double ww = wx * (0.3 + 0.3 * u(rng)), wl = wy * (0.6 + 0.8 * u(rng));
      const Rect b = u(rng) < 0.5 ? Rect{a.x0, a.y1 - 0.5, a.x0 + ww, a.y1 + wl} : Rect{a.x1 - 0.5, a.y0, a.x1 + wl, a.y0 + ww};
      if (fits(b, building_gap)) parts.push_back(b);
    }
    for (const auto& p : parts) {
      add_block(p, std::max(3.0, height * hs));
      obstacles.push_back(p);
    }
    ++i;
  }
  // Free-standing walls (garden walls, fences): 0.3 m thick, 1.5-3 m tall, along x or y.
  const int n_walls = std::max(2, static_cast<int>(std::round(80 * s * s)));
  for (int i = 0, tries = 0; i < n_walls && tries < 4000; ++tries) {
    const double len = std::max(3.0, (0.015 + 0.05 * u(rng)) * L);
    const double x0 = u(rng) * L, y0 = u(rng) * L;
    const Rect r = u(rng) < 0.5 ? Rect{x0, y0, x0 + len, y0 + 0.3} : Rect{x0, y0, x0 + 0.3, y0 + len};
    if (!fits(r, clearance)) continue;
    add_block(r, 1.5 + 1.5 * u(rng));
    obstacles.push_back(r);
    ++i;
  }
  // Trees: trunks as thin boxes with a crown box above head height.
  const int n_trees = std::max(3, static_cast<int>(std::round(250 * s * s)));
  for (int i = 0, tries = 0; i < n_trees && tries < 8000; ++tries) {
    const double x = u(rng) * L, y = u(rng) * L;
    const Rect trunk{x - 0.2, y - 0.2, x + 0.2, y + 0.2};
    if (!fits(trunk, clearance)) continue;
    const double g = terrain.height(x, y), h = 4.0 + 4.0 * u(rng), crown = 1.2 + u(rng);
    w.mesh.add_box({x, y, g + h / 2 - 0.5}, {0.2, 0.2, h / 2 + 0.5});
    w.mesh.add_box({x, y, g + h - crown / 2}, {crown, crown, crown / 2}, u(rng) * M_PI);
    obstacles.push_back(trunk);
    ++i;
  }
  add_boundary_walls(w.mesh, 0, 0, L, L, zmin - 1.0, zmax - zmin + 4.0, 0.5);
  w.bounds.min = {0, 0, zmin - 0.5};
  w.bounds.max = {L, L, zmax + 2.0};
  w.floor_levels = {zmin};
  const Eigen::Vector2d square = squares.front().first;  // open squares are kept free of obstacles
  w.ground_hint = Eigen::Vector3d(square.x(), square.y(), terrain.height(square.x(), square.y()));
  return w;
}

}  // namespace muitare::sim
