// Where a robot can stand and drive: a 2.5D grid of walkable surface cells (several per column for
// multi-floor worlds), found by casting rays straight down, with 4-neighbour edges where a robot can pass
// (small height step, both cells clear). Used for start poses, connectivity checks, explorable volume and
// the free-space overlay of pictures.
#pragma once

#include "sim/lidar/ray_caster.hpp"
#include "sim/world/world.hpp"

#include <cstdint>
#include <vector>

namespace muitare::sim {

struct FreeSpaceConfig {
  double cell_m = 0.5;
  double max_slope_deg = 20.0;   // steeper surfaces are not walkable
  double clearance_m = 1.0;      // free height needed above a surface
  double max_step_m = 0.2;       // height change allowed between neighbour cells, on top of the slope
  int erosion_cells = 1;         // a cell counts as drivable only if this many cells around are walkable
};

struct WalkableCell {
  int ix = 0, iy = 0;
  float z = 0;          // surface height, W
  float headroom = 0;   // free height above the surface (up to the next surface, or to the top of the bounds)
  int floor = 0;        // index into World::floor_levels of the nearest floor level
  int component = -1;   // connected component id (drivable cells only), -1 when not drivable
  bool drivable = false;
};

class FreeSpaceGraph {
 public:
  FreeSpaceGraph(const World& world, const RayCaster& caster, const FreeSpaceConfig& config = {});

  const FreeSpaceConfig& config() const { return config_; }
  const std::vector<WalkableCell>& cells() const { return cells_; }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  double x0() const { return x0_; }
  double y0() const { return y0_; }
  Eigen::Vector3d cell_centre(const WalkableCell& c) const;
  // Neighbour cell indices (drivable edges) of cell i.
  const std::vector<int>& neighbours(int i) const { return adjacency_[i]; }
  // The robots' free space: the component holding the world's ground hint (generated worlds), else the
  // one with the most cells (user meshes); -1 if nothing is drivable. Roofs and block tops are other
  // components.
  int main_component() const { return main_; }
  int component_size(int component) const;
  // Floors (indices into World::floor_levels) that have at least one cell of `component`.
  std::vector<int> floors_of_component(int component) const;
  // The drivable cell whose surface is nearest below/at p (same column, |dz| < 1.5 m), or -1.
  int cell_at(const Eigen::Vector3d& p) const;

 private:
  FreeSpaceConfig config_;
  int nx_ = 0, ny_ = 0;
  double x0_ = 0, y0_ = 0;
  std::vector<WalkableCell> cells_;
  std::vector<std::vector<int>> column_;  // cell indices per column (ix + iy * nx)
  std::vector<std::vector<int>> adjacency_;
  std::vector<int> component_sizes_;
  int largest_ = -1, main_ = -1;
};

}  // namespace muitare::sim
