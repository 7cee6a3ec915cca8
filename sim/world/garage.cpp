// The multi-storey garage: a 5-floor block with regular pillar grids, straight ramps alternating between
// its east and west ends, parapets, a service core, and a wide single-level pillared deck in front.
// Floors are identical on purpose (perceptual aliasing) except for a few seeded parked cars.
#include "sim/scenario_config.hpp"
#include "sim/world/world_factory.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace muitare::sim {
namespace {

constexpr int kFloors = 5;
constexpr double kFloorHeight = 3.2;
constexpr double kSlab = 0.3;
constexpr double kRampLength = 18.0;
constexpr double kRampWidth = 4.0;
constexpr double kRampMargin = 5.0;  // free strip between a ramp's low end and the end wall
constexpr double kPillarSpacing = 8.0;
constexpr double kPillarHalf = 0.3;
constexpr double kParapet = 1.1;
constexpr double kWall = 0.25;

struct Rect {
  double x0, y0, x1, y1;
  bool overlaps(const Rect& o, double margin) const {
    return x0 - margin < o.x1 && o.x0 < x1 + margin && y0 - margin < o.y1 && o.y0 < y1 + margin;
  }
};

// Slab [r] minus holes: split by cutting along the holes' x/y edges into a grid of rectangles.
void add_slab_with_holes(TriangleMesh& mesh, const Rect& r, const std::vector<Rect>& holes, double z_top) {
  std::vector<double> xs{r.x0, r.x1}, ys{r.y0, r.y1};
  for (const auto& h : holes) {
    xs.push_back(std::clamp(h.x0, r.x0, r.x1));
    xs.push_back(std::clamp(h.x1, r.x0, r.x1));
    ys.push_back(std::clamp(h.y0, r.y0, r.y1));
    ys.push_back(std::clamp(h.y1, r.y0, r.y1));
  }
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  std::sort(ys.begin(), ys.end());
  ys.erase(std::unique(ys.begin(), ys.end()), ys.end());
  // Merge cells row by row into maximal x-runs to keep the triangle count low.
  for (size_t j = 0; j + 1 < ys.size(); ++j) {
    const double cy = (ys[j] + ys[j + 1]) / 2;
    size_t i = 0;
    while (i + 1 < xs.size()) {
      auto in_hole = [&](size_t k) {
        const double cx = (xs[k] + xs[k + 1]) / 2;
        for (const auto& h : holes)
          if (cx > h.x0 && cx < h.x1 && cy > h.y0 && cy < h.y1) return true;
        return false;
      };
      if (in_hole(i)) {
        ++i;
        continue;
      }
      size_t k = i;
      while (k + 2 < xs.size() && !in_hole(k + 1)) ++k;
      mesh.add_box_minmax({xs[i], ys[j], z_top - kSlab}, {xs[k + 1], ys[j + 1], z_top});
      i = k + 1;
    }
  }
}

}  // namespace

World make_garage_world(uint64_t seed, double s) {
  if (!(s >= 0.35 && s <= 4.0)) throw ScenarioError("scenario field 'size_scale': the garage needs 0.35..4");
  World w;
  w.name = "garage";
  std::mt19937_64 rng(seed ^ 0x67617261676555ULL);
  const double X = 140 * s, Y = 130 * s;
  const Rect deck{0, 0, X, 45 * s};
  const Rect block{std::max(2.0, 20 * s), 45 * s, X - std::max(2.0, 20 * s), Y - 5 * s};
  const double top_z = (kFloors - 1) * kFloorHeight;

  // Ramp footprints: floor k -> k+1; even k at the east end (low end east), odd k at the west end; two
  // lanes along the north wall so a hole in slab k+1 never lies under ramp k+1.
  struct RampSpec {
    Rect r;
    bool low_at_x0;
  };
  std::vector<RampSpec> ramps;
  const double lane_e_y1 = block.y1 - 1.5, lane_w_y1 = block.y1 - 1.5 - kRampWidth - 3.0;
  for (int k = 0; k + 1 < kFloors; ++k) {
    if (k % 2 == 0) {
      const double x1 = block.x1 - kRampMargin;
      ramps.push_back({{x1 - kRampLength, lane_e_y1 - kRampWidth, x1, lane_e_y1}, false});
    } else {
      const double x0 = block.x0 + kRampMargin;
      ramps.push_back({{x0, lane_w_y1 - kRampWidth, x0 + kRampLength, lane_w_y1}, true});
    }
  }

  // Ground slab under everything, the deck's roof and the deck's and block's outer walls.
  w.mesh.add_box_minmax({-1, -1, -0.5}, {X + 1, Y + 1, 0.0});
  add_boundary_walls(w.mesh, 0, 0, X, Y, 0.0, kFloorHeight, kWall);
  w.mesh.add_box_minmax({deck.x0, deck.y0, kFloorHeight - kSlab}, {deck.x1, deck.y1, kFloorHeight});
  for (double x = kPillarSpacing * 1.25; x < deck.x1 - 2; x += kPillarSpacing * 1.25)
    for (double y = kPillarSpacing; y < deck.y1 - 2; y += kPillarSpacing)
      w.mesh.add_box({x, y, kFloorHeight / 2}, {0.4, 0.4, kFloorHeight / 2});
  // Block's outer walls on the ground floor (its south side is open to the deck).
  w.mesh.add_box_minmax({block.x0 - kWall, block.y0, 0}, {block.x0, block.y1, kFloorHeight});
  w.mesh.add_box_minmax({block.x1, block.y0, 0}, {block.x1 + kWall, block.y1, kFloorHeight});
  w.mesh.add_box_minmax({block.x0 - kWall, block.y1, 0}, {block.x1 + kWall, block.y1 + kWall, kFloorHeight});

  const double cx = (block.x0 + block.x1) / 2, cy = (block.y0 + block.y1) / 2;
  const Rect core{cx - 3, cy - 3, cx + 3, cy + 3};
  for (int f = 0; f < kFloors; ++f) {
    const double z = f * kFloorHeight;
    std::vector<Rect> holes;
    if (f > 0) holes.push_back(ramps[f - 1].r);
    if (f > 0) add_slab_with_holes(w.mesh, block, holes, z);
    const double wall_h = f == 0 ? 0.0 : (f == kFloors - 1 ? kParapet : kFloorHeight - kSlab);
    if (f > 0) {  // parapets/walls of the upper floors, open sides on the south for light (parapet only)
      w.mesh.add_box_minmax({block.x0 - kWall, block.y0 - kWall, z}, {block.x1 + kWall, block.y0, z + kParapet});
      w.mesh.add_box_minmax({block.x0 - kWall, block.y0, z}, {block.x0, block.y1, z + wall_h});
      w.mesh.add_box_minmax({block.x1, block.y0, z}, {block.x1 + kWall, block.y1, z + wall_h});
      w.mesh.add_box_minmax({block.x0 - kWall, block.y1, z}, {block.x1 + kWall, block.y1 + kWall, z + wall_h});
    }
    // Guard rails around the hole of the ramp arriving here (open at its top end).
    if (f > 0) {
      const RampSpec& rs = ramps[f - 1];
      const Rect& h = rs.r;
      w.mesh.add_box_minmax({h.x0, h.y0 - 0.2, z}, {h.x1, h.y0, z + kParapet});
      w.mesh.add_box_minmax({h.x0, h.y1, z}, {h.x1, h.y1 + 0.2, z + kParapet});
      if (rs.low_at_x0)
        w.mesh.add_box_minmax({h.x0 - 0.2, h.y0 - 0.2, z}, {h.x0, h.y1 + 0.2, z + kParapet});
      else
        w.mesh.add_box_minmax({h.x1, h.y0 - 0.2, z}, {h.x1 + 0.2, h.y1 + 0.2, z + kParapet});
    }
    // The ramp leaving this floor: a closed wedge from this floor up to the next.
    if (f + 1 < kFloors) {
      const RampSpec& rs = ramps[f];
      const double zl = rs.low_at_x0 ? z : z + kFloorHeight, zh = rs.low_at_x0 ? z + kFloorHeight : z;
      w.mesh.add_ramp(rs.r.x0, rs.r.x1, rs.r.y0, rs.r.y1, z - kSlab + 0.05, zl, zh, 0);
      const double ymid = (rs.r.y0 + rs.r.y1) / 2;
      Ramp ramp;
      ramp.from_floor = f;
      ramp.to_floor = f + 1;
      ramp.bottom = {rs.low_at_x0 ? rs.r.x0 : rs.r.x1, ymid, z};
      ramp.top = {rs.low_at_x0 ? rs.r.x1 : rs.r.x0, ymid, z + kFloorHeight};
      w.ramps.push_back(ramp);
    }
    // Pillars (same grid on every floor), kept clear of ramp lanes and holes on all floors.
    const double ceiling = f == kFloors - 1 ? 0.0 : kFloorHeight - kSlab;
    if (ceiling > 0) {
      for (double x = block.x0 + kPillarSpacing; x < block.x1 - 1; x += kPillarSpacing)
        for (double y = block.y0 + kPillarSpacing; y < block.y1 - 1; y += kPillarSpacing) {
          const Rect p{x - kPillarHalf, y - kPillarHalf, x + kPillarHalf, y + kPillarHalf};
          bool clear = !p.overlaps(core, 2.0);
          for (const auto& rs : ramps) clear = clear && !p.overlaps(rs.r, 2.5);
          if (clear) w.mesh.add_box({x, y, z + ceiling / 2}, {kPillarHalf, kPillarHalf, ceiling / 2});
        }
      w.mesh.add_box_minmax({core.x0, core.y0, z}, {core.x1, core.y1, z + ceiling});
    } else {
      w.mesh.add_box_minmax({core.x0, core.y0, z}, {core.x1, core.y1, z + 2.5});  // stair house on the roof
    }
    // A few parked cars at pillar-cell centres (the only differences between floors).
    std::bernoulli_distribution car(0.12);
    for (double x = block.x0 + kPillarSpacing * 1.5; x < block.x1 - kPillarSpacing; x += kPillarSpacing)
      for (double y = block.y0 + kPillarSpacing * 1.5; y < block.y1 - kPillarSpacing; y += kPillarSpacing) {
        if (!car(rng)) continue;
        const Rect c{x - 0.9, y - 2.1, x + 0.9, y + 2.1};
        bool clear = !c.overlaps(core, 2.0);
        for (const auto& rs : ramps) clear = clear && !c.overlaps(rs.r, 3.0);
        if (clear) w.mesh.add_box({x, y, z + 0.75}, {0.9, 2.1, 0.75});
      }
    w.floor_levels.push_back(z);
  }
  w.bounds.min = {0, 0, -0.5};
  w.bounds.max = {X, Y, top_z + 3.0};
  w.ground_hint = Eigen::Vector3d(4.0, 4.0, 0.0);  // on the deck, clear of its pillar grid
  return w;
}

}  // namespace muitare::sim
