#include "sim/world/free_space.hpp"

#include <algorithm>
#include <cmath>
#include <deque>

namespace muitare::sim {

FreeSpaceGraph::FreeSpaceGraph(const World& world, const RayCaster& caster, const FreeSpaceConfig& config)
    : config_(config) {
  const double cell = config.cell_m;
  x0_ = world.bounds.min.x();
  y0_ = world.bounds.min.y();
  nx_ = std::max(1, static_cast<int>(std::floor((world.bounds.max.x() - x0_) / cell)));
  ny_ = std::max(1, static_cast<int>(std::floor((world.bounds.max.y() - y0_) / cell)));
  column_.assign(static_cast<size_t>(nx_) * ny_, {});
  const float top = static_cast<float>(world.bounds.max.z() + 1.0);
  const float bottom = static_cast<float>(world.bounds.min.z() - 1.0);
  const float min_up = static_cast<float>(std::cos(config.max_slope_deg * M_PI / 180.0));
  const Eigen::Vector3f down(0, 0, -1);

  // Walkable surfaces per column: every upward-facing hit with enough free height above it.
  for (int iy = 0; iy < ny_; ++iy)
    for (int ix = 0; ix < nx_; ++ix) {
      const float x = static_cast<float>(x0_ + (ix + 0.5) * cell), y = static_cast<float>(y0_ + (iy + 0.5) * cell);
      float z = top;
      float ceiling = 1e30f;  // height of the surface above the current one (none yet)
      bool previous_faced_down = true;  // nothing above: open sky
      for (int guard = 0; guard < 64 && z > bottom; ++guard) {
        const RayHit h = caster.cast({x, y, z}, down, 0.0f, z - bottom);
        if (!h.hit) break;
        const float hz = z - h.distance;
        // Solids are closed: below an upward-facing surface the ray is inside one until it leaves through
        // a downward-facing one, so a floor counts only when the surface above it faced down (or none).
        const bool outside = previous_faced_down;
        previous_faced_down = h.normal.z() < 0;
        if (outside && h.normal.z() >= min_up && ceiling - hz >= config.clearance_m) {
          WalkableCell c;
          c.ix = ix;
          c.iy = iy;
          c.z = hz;
          c.headroom = std::min(ceiling, top) - hz;
          double best = 1e30;
          for (size_t f = 0; f < world.floor_levels.size(); ++f)
            if (std::abs(world.floor_levels[f] - hz) < best) {
              best = std::abs(world.floor_levels[f] - hz);
              c.floor = static_cast<int>(f);
            }
          column_[ix + iy * nx_].push_back(static_cast<int>(cells_.size()));
          cells_.push_back(c);
        }
        ceiling = hz;
        z = hz - 1e-3f;
      }
    }

  // Neighbour candidates: same surface sheet in the adjacent column (height within slope + step).
  const double max_dz = cell * std::tan(config.max_slope_deg * M_PI / 180.0) + config.max_step_m;
  auto neighbour_in = [&](int ix, int iy, float z) -> int {
    if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) return -1;
    int best = -1;
    double best_dz = max_dz;
    for (int j : column_[ix + iy * nx_])
      if (std::abs(cells_[j].z - z) <= best_dz) {
        best_dz = std::abs(cells_[j].z - z);
        best = j;
      }
    return best;
  };
  // Erosion: drivable only if every cell within erosion_cells (Chebyshev) is walkable at about this height.
  const int e = config.erosion_cells;
  for (auto& c : cells_) {
    bool ok = true;
    for (int dy = -e; dy <= e && ok; ++dy)
      for (int dx = -e; dx <= e && ok; ++dx) {
        if (!dx && !dy) continue;
        const int j = neighbour_in(c.ix + dx, c.iy + dy, c.z);
        if (j < 0 || std::abs(cells_[j].z - c.z) > max_dz * std::max(std::abs(dx), std::abs(dy))) ok = false;
      }
    c.drivable = ok;
  }
  adjacency_.assign(cells_.size(), {});
  static const int kDx[4] = {1, -1, 0, 0}, kDy[4] = {0, 0, 1, -1};
  for (size_t i = 0; i < cells_.size(); ++i) {
    if (!cells_[i].drivable) continue;
    for (int k = 0; k < 4; ++k) {
      const int j = neighbour_in(cells_[i].ix + kDx[k], cells_[i].iy + kDy[k], cells_[i].z);
      if (j >= 0 && cells_[j].drivable) adjacency_[i].push_back(j);
    }
  }
  // Connected components by breadth-first search (deterministic: cells in column order).
  int next = 0;
  for (size_t s = 0; s < cells_.size(); ++s) {
    if (!cells_[s].drivable || cells_[s].component >= 0) continue;
    std::deque<int> queue{static_cast<int>(s)};
    cells_[s].component = next;
    int size = 0;
    while (!queue.empty()) {
      const int i = queue.front();
      queue.pop_front();
      ++size;
      for (int j : adjacency_[i])
        if (cells_[j].component < 0) {
          cells_[j].component = next;
          queue.push_back(j);
        }
    }
    component_sizes_.push_back(size);
    if (largest_ < 0 || size > component_sizes_[largest_]) largest_ = next;
    ++next;
  }
  main_ = largest_;
  if (world.ground_hint) {
    const int j = cell_at(*world.ground_hint + Eigen::Vector3d(0, 0, 0.3));
    if (j >= 0 && cells_[j].component >= 0) main_ = cells_[j].component;
  }
}

Eigen::Vector3d FreeSpaceGraph::cell_centre(const WalkableCell& c) const {
  return {x0_ + (c.ix + 0.5) * config_.cell_m, y0_ + (c.iy + 0.5) * config_.cell_m, c.z};
}

int FreeSpaceGraph::component_size(int component) const {
  return component >= 0 && component < static_cast<int>(component_sizes_.size()) ? component_sizes_[component] : 0;
}

std::vector<int> FreeSpaceGraph::floors_of_component(int component) const {
  std::vector<int> floors;
  for (const auto& c : cells_)
    if (c.component == component && std::find(floors.begin(), floors.end(), c.floor) == floors.end())
      floors.push_back(c.floor);
  std::sort(floors.begin(), floors.end());
  return floors;
}

int FreeSpaceGraph::cell_at(const Eigen::Vector3d& p) const {
  const int ix = static_cast<int>(std::floor((p.x() - x0_) / config_.cell_m));
  const int iy = static_cast<int>(std::floor((p.y() - y0_) / config_.cell_m));
  if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) return -1;
  int best = -1;
  double best_dz = 1.5;
  for (int j : column_[ix + iy * nx_])
    if (cells_[j].drivable && p.z() - cells_[j].z > -0.5 && std::abs(p.z() - cells_[j].z) < best_dz) {
      best_dz = std::abs(p.z() - cells_[j].z);
      best = j;
    }
  return best;
}

}  // namespace muitare::sim
