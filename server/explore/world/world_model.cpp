#include "server/explore/world/world_model.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace muitare::explore {

namespace {
// A frontier is at the rim of a ground patch: at least this many of the 8 neighbouring columns are ground
// at about its height (a corridor seen at an angle leaves strips only two columns wide, so not more).
constexpr int kMinGroundNeighbours = 2;
// Sensor height estimate (add_scan): 5 cm bins of the height drop, at least this many points in the mode.
constexpr float kHeightHistogramBinM = 0.05f;
constexpr int kMinHeightSamples = 20;
constexpr float kMinSensorHeightM = 0.2f;
// Team robots seen in a scan are not map: points in a cylinder of this radius and height above their ground.
constexpr float kExclusionRadiusM = 1.0f;
constexpr float kExclusionHeightM = 1.2f;
// Points this far (and up to 1.5 m) below a ground level in its own column make it the top of a structure.
constexpr float kStructureGapM = 0.3f;
// Footprint: clearance beyond the robot's radius a node moves for (see place_footprint).
constexpr float kFootprintMarginM = 0.15f;
// How far into never-observed columns a frontier looks (see recompute_flags).
// 2 m with the session-4 completion rule; 1.5 m with kTargetVisits, so that a gap the graph does not bridge
// (more than 1 m) makes the rim a frontier (docs/explore.md, cause 3).
constexpr double kFrontierDepthM = 2.0;
constexpr double kFrontierDepthTargetVisitsM = 1.5;
// Cell layers (floor_layers.hpp): a floor's layer starts this far under its ground (its slab, the ceiling
// of the storey below seen from there, belongs to it); two floors are at least this far apart.
constexpr double kLayerBelowFloorM = 0.5;
constexpr double kMinFloorSeparationM = 2.0;
// A height is a floor when this many columns (0.5 m: 50 m2) that hold more than one ground level have one
// within a bin of it: a storey seen from below (its ceiling) or above. A 4 m ramp rises a bin every 1.1 m.
constexpr int kMinFloorColumns = 200;
}  // namespace

bool WorldModel::excluded(const Eigen::Vector3f& p) const {
  for (const Eigen::Vector3f& c : exclusion_centres_) {
    if ((p.head<2>() - c.head<2>()).squaredNorm() <= kExclusionRadiusM * kExclusionRadiusM && p.z() >= c.z() - 0.1f &&
        p.z() <= c.z() + kExclusionHeightM)
      return true;
  }
  return false;
}

WorldModel::WorldModel(const ExploreConfig& config)
    : config_(config),
      sensor_height_m_(config.sensor_height_m),
      layers_(config.cell_size_z_m, kLayerBelowFloorM, kMinFloorSeparationM) {}

size_t WorldModel::add_scan(const Eigen::Isometry3d& T_M_S, std::span<const Eigen::Vector3f> points_S) {
  if (!T_M_S.matrix().allFinite()) return points_S.size();
  const Eigen::Isometry3f T = T_M_S.cast<float>();
  const Eigen::Vector3f origin = T.translation();
  const float rmin = static_cast<float>(config_.min_point_range_m);
  const float rmax = static_cast<float>(config_.max_point_range_m);
  const double res = config_.column_size_m;
  size_t dropped = 0;
  // Far points open the free space above near ground only with kTargetVisits (recompute_ground): the
  // session-4 rule measured worse with it (docs/explore.md, session 6), so it keeps every point an obstacle.
  const float obstacle_range = config_.completion_rule == CompletionRule::kTargetVisits
                                   ? static_cast<float>(config_.obstacle_range_m)
                                   : std::numeric_limits<float>::infinity();
  const float scan_ground_z = origin.z() - static_cast<float>(sensor_height_m_);  // this scan's floor
  ++scans_;
  // Height of the sensor above the ground it stands on, measured from this scan: the most common height
  // drop to the points 1.5-8 m around it (flat ground is one height; walls and boxes spread over many).
  std::array<int, kHeightHistogramBins> height_histogram{};
  for (const Eigen::Vector3f& pS : points_S) {
    if (!pS.allFinite()) {
      ++dropped;
      continue;
    }
    const float range = pS.norm();
    if (range < rmin || range > rmax) {
      ++dropped;
      continue;
    }
    const Eigen::Vector3f p = T * pS;
    int ix = 0, iy = 0, iz = 0;
    if (!grid_index(p.x(), res, &ix) || !grid_index(p.y(), res, &iy) ||
        !grid_index(p.z(), config_.ground_bin_m, &iz)) {
      ++dropped;
      continue;
    }
    if (excluded(p)) {
      ++dropped;
      continue;
    }
    insert_ground_point(ix, iy, p, range <= obstacle_range,
                        std::abs(p.z() - scan_ground_z) <= static_cast<float>(config_.ground_tolerance_m));
    insert_surface_point(p, range, scan_ground_z);
    const float dxy2 = (p.head<2>() - origin.head<2>()).squaredNorm();
    const int hb = static_cast<int>(std::floor((origin.z() - p.z()) / kHeightHistogramBinM));
    if (dxy2 >= 1.5f * 1.5f && dxy2 <= 8.0f * 8.0f && hb >= 0 && hb < kHeightHistogramBins) ++height_histogram[hb];
  }
  const int mode = static_cast<int>(std::max_element(height_histogram.begin(), height_histogram.end()) -
                                    height_histogram.begin());
  if (height_histogram[mode] >= kMinHeightSamples && (mode + 0.5f) * kHeightHistogramBinM >= kMinSensorHeightM) {
    const double h = (mode + 0.5) * kHeightHistogramBinM;
    sensor_height_m_ = measured_scans_ == 0 ? h : 0.9 * sensor_height_m_ + 0.1 * h;
    ++measured_scans_;
  }
  // The blind zone under the sensor: assumed ground at the sensor's foot (see footprint_fill_radius_m).
  const float zg = origin.z() - static_cast<float>(sensor_height_m_);
  // The first ground a robot stands on: the first floor once a second one is found (detect_floors).
  if (!has_start_ground_) start_ground_z_ = zg, has_start_ground_ = true;
  const double r = config_.footprint_fill_radius_m;
  int cx = 0, cy = 0;
  if (r > 0 && grid_index(origin.x(), res, &cx) && grid_index(origin.y(), res, &cy)) {
    const int n = static_cast<int>(std::ceil(r / res));
    for (int dx = -n; dx <= n; ++dx) {
      for (int dy = -n; dy <= n; ++dy) {
        const double ddx = (cx + dx + 0.5) * res - origin.x(), ddy = (cy + dy + 0.5) * res - origin.y();
        if (ddx * ddx + ddy * ddy > r * r) continue;
        Column& c = columns_.get(cx + dx, cy + dy);
        c.fill_z = zg;
        c.has_fill = true;
        mark_dirty(cx + dx, cy + dy, c);
      }
    }
  }
  return dropped;
}

void WorldModel::mark_dirty(int ix, int iy, Column& c) {
  if (!c.dirty) {
    c.dirty = true;
    dirty_.push_back({ix, iy});
  }
}

void WorldModel::log_change(int ix, int iy, Column& c) {
  if (!c.logged) {
    c.logged = true;
    changed_.push_back({ix, iy});
  }
}

std::vector<WorldModel::ColumnIndex> WorldModel::take_changed_columns() {
  for (const ColumnIndex& ci : changed_) columns_.find(ci.ix, ci.iy)->logged = false;
  std::vector<ColumnIndex> out;
  out.swap(changed_);
  return out;
}

bool WorldModel::stale(const Column& c, const ZBin& b) const {
  const int k = config_.stale_obstacle_scans;
  return k > 0 && c.floor_scans - b.floor_scans_at_hit >= static_cast<uint32_t>(k);
}

void WorldModel::insert_ground_point(int ix, int iy, const Eigen::Vector3f& p, bool near, bool floor_hit) {
  Column& c = columns_.get(ix, iy);
  const float z = p.z();
  if (floor_hit && config_.stale_obstacle_scans > 0 && c.last_floor_scan != scans_) {
    // One more scan hit this floor: a bin it makes stale changes the column's ground.
    c.last_floor_scan = scans_;
    ++c.floor_scans;
    for (const ZBin& b : c.bins)
      if (c.floor_scans - b.floor_scans_at_hit == static_cast<uint32_t>(config_.stale_obstacle_scans)) mark_dirty(ix, iy, c);
  }
  const int iz = static_cast<int>(std::floor(z / config_.ground_bin_m));
  auto it = std::lower_bound(c.bins.begin(), c.bins.end(), iz, [](const ZBin& b, int v) { return b.iz < v; });
  if (it == c.bins.end() || it->iz != iz) {
    it = c.bins.insert(it, ZBin{iz, z, z, p.x(), p.x(), p.y(), p.y(), 0, 0});
    mark_dirty(ix, iy, c);
  }
  if (z < it->z_min || z > it->z_max) mark_dirty(ix, iy, c);
  // A grown extent matters only to the footprint of the neighbours (with a footprint model).
  if (config_.robot_radius_m > 0 && (p.x() < it->x_min || p.x() > it->x_max || p.y() < it->y_min || p.y() > it->y_max))
    mark_dirty(ix, iy, c);
  if (near && it->near_count++ == 0) mark_dirty(ix, iy, c);  // no longer far-only (recompute_ground)
  if (stale(c, *it)) mark_dirty(ix, iy, c);  // hit again: no longer stale
  it->floor_scans_at_hit = c.floor_scans;
  it->z_min = std::min(it->z_min, z);
  it->z_max = std::max(it->z_max, z);
  it->x_min = std::min(it->x_min, p.x());
  it->x_max = std::max(it->x_max, p.x());
  it->y_min = std::min(it->y_min, p.y());
  it->y_max = std::max(it->y_max, p.y());
  ++it->count;
}

bool WorldModel::blocks(const ZBin& b, float ground_z) const {
  const float tol = static_cast<float>(config_.ground_tolerance_m);
  const float clear = static_cast<float>(config_.clearance_m);
  return b.z_max > ground_z + tol + 0.2f && b.z_min < ground_z + clear;
}

namespace {
// Squared distance from (x, y) to an axis-aligned rectangle (0 inside).
float rect_distance2(float x0, float x1, float y0, float y1, float x, float y) {
  const float ex = std::max({x0 - x, 0.f, x - x1}), ey = std::max({y0 - y, 0.f, y - y1});
  return ex * ex + ey * ey;
}
}  // namespace

bool WorldModel::footprint_fits(float x, float y, float z) const {
  const float radius = static_cast<float>(config_.robot_radius_m);
  if (radius <= 0) return true;
  const double res = config_.column_size_m;
  int x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  if (!grid_index(x - radius, res, &x0) || !grid_index(x + radius, res, &x1) || !grid_index(y - radius, res, &y0) ||
      !grid_index(y + radius, res, &y1))
    return false;
  for (int ix = x0; ix <= x1; ++ix) {
    for (int iy = y0; iy <= y1; ++iy) {
      const Column* c = column(ix, iy);
      if (c == nullptr) continue;
      for (const ZBin& b : c->bins) {
        if (!blocks(b, z)) continue;
        if (rect_distance2(b.x_min, b.x_max, b.y_min, b.y_max, x, y) < radius * radius) return false;
      }
    }
  }
  return true;
}

// Footprint: the distance from a point in the column to the nearest obstacle (a bin in the clearance band of
// a neighbouring column, by its points' xy extent); the robot's centre stands at the column centre when that
// keeps robot_radius_m, else at the best of a 5 x 5 grid of points inside the column (nearest the centre
// among equals). Obstacles more than a column away are beyond any radius up to half a column plus margin.
void WorldModel::place_footprint(int ix, int iy, GroundLevel& g) const {
  g.offset_x = g.offset_y = 0;
  g.fits = true;
  const float radius = static_cast<float>(config_.robot_radius_m);
  if (radius <= 0) return;
  const double res = config_.column_size_m;
  const float cx = static_cast<float>((ix + 0.5) * res), cy = static_cast<float>((iy + 0.5) * res);
  struct Rect {
    float x0, x1, y0, y1;
  };
  std::array<Rect, 64> obstacles;
  int n = 0;
  for (int dx = -1; dx <= 1; ++dx) {
    for (int dy = -1; dy <= 1; ++dy) {
      if (dx == 0 && dy == 0) continue;
      const Column* nb = column(ix + dx, iy + dy);
      if (nb == nullptr) continue;
      for (const ZBin& b : nb->bins) {
        if (blocks(b, g.z) && n < static_cast<int>(obstacles.size()))
          obstacles[n++] = Rect{b.x_min, b.x_max, b.y_min, b.y_max};
      }
    }
  }
  auto clearance2 = [&](float x, float y) {
    float best = 1e30f;
    for (int i = 0; i < n; ++i) {
      best = std::min(best, rect_distance2(obstacles[i].x0, obstacles[i].x1, obstacles[i].y0, obstacles[i].y1, x, y));
    }
    return best;
  };
  // The node moves when the centre keeps less than the radius plus a margin (a centre that just touches
  // leaves the edges to its neighbours pinched), towards the point with the most clearance up to that.
  const float r2 = radius * radius, want = (radius + kFootprintMarginM) * (radius + kFootprintMarginM);
  if (clearance2(cx, cy) >= want) return;
  const float step = static_cast<float>(res) / 5;
  float best = -1, best_off = 0;
  for (int i = -2; i <= 2; ++i) {
    for (int j = -2; j <= 2; ++j) {
      const float ox = i * step, oy = j * step;
      const float c2 = std::min(clearance2(cx + ox, cy + oy), want);
      const float off = ox * ox + oy * oy;
      if (c2 > best || (c2 == best && off < best_off)) {
        best = c2;
        best_off = off;
        g.offset_x = ox;
        g.offset_y = oy;
      }
    }
  }
  g.fits = best >= r2;
}

void WorldModel::count_voxel(const SurfaceVoxel& v, int sign) {
  if (!v.from_level) return;
  CellCounts& cc = cells_[v.cell];
  cc.surface += sign;
  if (!v.resolved()) cc.uncovered += sign;
}

void WorldModel::insert_surface_point(const Eigen::Vector3f& p, float range, float scan_ground_z) {
  const double res = config_.voxel_size_m;
  const Index3 vi{static_cast<int>(std::floor(p.x() / res)), static_cast<int>(std::floor(p.y() / res)),
                  static_cast<int>(std::floor(p.z() / res))};
  if (!index_in_range(vi)) return;
  const auto [id, inserted] = voxel_index_.try_emplace(pack_key(vi), static_cast<uint32_t>(voxels_.size()));
  if (inserted) {
    SurfaceVoxel v;
    v.z_min = v.z_max = p.z();
    v.seen_from_z_min = v.seen_from_z_max = scan_ground_z;
    v.cell = cell_key(Eigen::Vector3d((vi.x + 0.5) * res, (vi.y + 0.5) * res, (vi.z + 0.5) * res));
    voxels_.push_back(v);
    cell_voxels_[v.cell].push_back(*id);
    cells_[v.cell];  // the cell exists (unexplored until seen from its floor)
  }
  SurfaceVoxel& v = voxels_[*id];
  v.sum += p;
  ++v.count;
  v.z_min = std::min(v.z_min, p.z());
  v.z_max = std::max(v.z_max, p.z());
  v.seen_from_z_min = std::min(v.seen_from_z_min, scan_ground_z);
  v.seen_from_z_max = std::max(v.seen_from_z_max, scan_ground_z);
  // Without floors (one level) everything counts.
  const bool from_level =
      v.from_level || layers_.floors().empty() || unpack_key(v.cell).z == layers_.layer(scan_ground_z);
  const bool covered = v.covered || range <= config_.coverage_range_m;
  if (from_level != v.from_level || covered != v.covered) {
    count_voxel(v, -1);
    if (covered && !v.covered) ++covered_count_;
    v.from_level = from_level;
    v.covered = covered;
    count_voxel(v, +1);
  }
}

// Ground levels of one column: chains of bins with no vertical gap larger than ground_tolerance_m; the top
// of a chain is a ground surface when nothing is observed within clearance_m above it.
void WorldModel::recompute_ground(Column& c) const {
  c.ground.clear();
  const float tol = static_cast<float>(config_.ground_tolerance_m);
  const float clear = static_cast<float>(config_.clearance_m);
  // Points seen only from beyond obstacle_range_m do not close the free space above a lower surface: far
  // points are placed by a keyframe pose whose yaw error moves them sideways by range x error (a wall or
  // pillar 21 m away landed in the middle of a 3 m corridor the robot had driven through, and walls seen
  // at grazing angles 13-16 m away fill the columns in front of them), so such a bin is dropped when it
  // lies in the clearance band of a surface seen from nearer below it (a bin seen from within range, or the
  // assumed ground of the blind zone). A column seen only from afar keeps all its points (a far wall stays
  // a wall until seen from near).
  // Likewise a stale bin (stale_obstacle_scans later scans hit the floor below it and not it): a scan that
  // hits a column's floor hits what stands on that floor there too, with the rings above it at the same
  // azimuth, so a real obstacle is hit again and a point misplaced by a drifted keyframe pose is not. Walls
  // seen again and again from further on were smeared over 1.5-2 m and closed the doors the robot had come
  // through (rooms/1 seed 2: rooms left unreachable, declared complete at 86.5 %).
  std::vector<const ZBin*> bins;
  bins.reserve(c.bins.size());
  float near_below = c.has_fill ? c.fill_z : -1e30f;  // top of the highest near surface so far
  for (const ZBin& b : c.bins) {
    const bool weak = b.near_count == 0 || stale(c, b);
    if (weak && b.z_min > near_below + tol && b.z_min <= near_below + clear) continue;
    if (!weak) near_below = std::max(near_below, b.z_max);
    bins.push_back(&b);
  }
  size_t i = 0;
  while (i < bins.size()) {
    size_t j = i;
    while (j + 1 < bins.size() && bins[j + 1]->z_min <= bins[j]->z_max + tol) ++j;
    const float top = bins[j]->z_max;
    const bool free_above = j + 1 >= bins.size() || bins[j + 1]->z_min > top + clear;
    if (free_above) c.ground.push_back(GroundLevel{top, false, false});
    i = j + 1;
  }
  bool observed = false;  // real points near the assumed ground override it
  for (const ZBin* b : bins) observed = observed || (b->z_max >= c.fill_z - 1.0f && b->z_min <= c.fill_z + clear);
  if (c.has_fill && !observed) {
    GroundLevel g{c.fill_z, false, false};
    c.ground.insert(std::lower_bound(c.ground.begin(), c.ground.end(), g.z,
                                     [](const GroundLevel& a, float z) { return a.z < z; }),
                    g);
  }
}

bool WorldModel::observed_near(const Column* c, float z, float below, float above) {
  if (c == nullptr) return false;
  if (c->has_fill && c->fill_z >= z - below && c->fill_z <= z + above) return true;
  for (const ZBin& b : c->bins) {
    if (b.z_max >= z - below && b.z_min <= z + above) return true;
  }
  return false;
}

void WorldModel::recompute_flags(int ix, int iy, Column& c) {
  const float clear = static_cast<float>(config_.clearance_m);
  const double res = config_.column_size_m;
  // A frontier looks into kFrontierDepthM (at least 2 columns) of never-observed ground: not a ring gap.
  const int depth = std::max(2, static_cast<int>(std::lround(frontier_depth_m() / res)));
  static constexpr int kDirs[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  const float step = static_cast<float>(config_.max_step_m);
  for (GroundLevel& g : c.ground) {
    // Only the rim of a ground patch is a frontier, not a thin strip such as the top of a wall: at least
    // kMinGroundNeighbours of the 8 neighbouring columns must have ground at about this height.
    int ground_neighbours = 0;
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        const Column* n = (dx == 0 && dy == 0) ? nullptr : column(ix + dx, iy + dy);
        if (n == nullptr) continue;
        for (const GroundLevel& o : n->ground) {
          if (std::abs(o.z - g.z) <= step) {
            ++ground_neighbours;
            break;
          }
        }
      }
    }
    // The top of a vertical structure (a wall, a crate: its face was hit below the top in this column) is
    // not ground a robot explores from, however many neighbours it has (diagonal walls cover several columns).
    bool structure_top = false;
    for (const ZBin& b : c.bins) structure_top = structure_top || (b.z_max < g.z - kStructureGapM && b.z_max >= g.z - 1.5f);
    bool frontier = false;
    for (const auto& d : kDirs) {
      if (ground_neighbours < kMinGroundNeighbours || structure_top) break;
      bool open = true;
      for (int k = 1; k <= depth && open; ++k) open = !observed_near(column(ix + k * d[0], iy + k * d[1]), g.z, 1.5f, clear);
      if (open) {
        frontier = true;
        break;
      }
    }
    bool near_obstacle = false;
    for (int dx = -1; dx <= 1 && !near_obstacle; ++dx) {
      for (int dy = -1; dy <= 1 && !near_obstacle; ++dy) {
        if (dx == 0 && dy == 0) continue;
        const Column* n = column(ix + dx, iy + dy);
        if (n == nullptr) continue;
        for (const ZBin& b : n->bins) {
          if (blocks(b, g.z)) {
            near_obstacle = true;
            break;
          }
        }
      }
    }
    if (near_obstacle != g.near_obstacle) {
      g.near_obstacle = near_obstacle;
      log_change(ix, iy, c);
    }
    GroundLevel placed = g;
    place_footprint(ix, iy, placed);
    if (placed.offset_x != g.offset_x || placed.offset_y != g.offset_y || placed.fits != g.fits) {
      g.offset_x = placed.offset_x;
      g.offset_y = placed.offset_y;
      g.fits = placed.fits;
      log_change(ix, iy, c);
    }
    if (frontier != g.frontier) {
      g.frontier = frontier;
      count_frontier(ix, iy, g.z, frontier ? 1 : -1);
      log_change(ix, iy, c);
    }
  }
}

void WorldModel::update() {
  if (dirty_.empty()) return;
  const double res = config_.column_size_m;
  const int reach = std::max(2, static_cast<int>(std::lround(frontier_depth_m() / res)));
  // 1. Ground levels of the touched columns (their frontier flags leave the cell counts until step 2).
  for (const ColumnIndex& ci : dirty_) {
    Column& c = *columns_.find(ci.ix, ci.iy);
    c.dirty = false;
    for (const GroundLevel& g : c.ground) {
      if (g.frontier) count_frontier(ci.ix, ci.iy, g.z, -1);
    }
    count_levels(c, -1);
    recompute_ground(c);
    count_levels(c, +1);
    log_change(ci.ix, ci.iy, c);
  }
  // 2. Flags of every column whose flags read a touched column: the 3 x 3 neighbourhood (ground neighbours,
  // obstacles) and the frontier look-ahead lines. Each once (stamp); the order does not matter, as flags
  // read only the neighbours' bins and ground levels, which step 1 finished.
  ++update_count_;
  for (const ColumnIndex& ci : dirty_) {
    for (int dx = -reach; dx <= reach; ++dx) {
      for (int dy = -reach; dy <= reach; ++dy) {
        if (!(dx == 0 || dy == 0 || std::abs(dx) <= 1 || std::abs(dy) <= 1)) continue;
        Column* c = columns_.find(ci.ix + dx, ci.iy + dy);
        if (c == nullptr || c->flags_stamp == update_count_) continue;
        c->flags_stamp = update_count_;
        recompute_flags(ci.ix + dx, ci.iy + dy, *c);
      }
    }
  }
  dirty_.clear();
  detect_floors();
}

void WorldModel::count_levels(const Column& c, int sign) {
  if (c.ground.size() < 2) return;
  for (const GroundLevel& g : c.ground) {
    const int bin = static_cast<int>(std::floor(g.z / config_.ground_bin_m));
    if ((level_histogram_[bin] += sign) == 0) level_histogram_.erase(bin);
  }
}

// A new floor: the first bin (bottom up) whose columns, with its two neighbour bins, reach kMinFloorColumns
// away from every known floor; its height is their mean.
void WorldModel::detect_floors() {
  for (const auto& [bin, n] : level_histogram_) {
    auto count = [&](int b) {
      auto it = level_histogram_.find(b);
      return it == level_histogram_.end() ? 0 : it->second;
    };
    const int lo = count(bin - 1), hi = count(bin + 1), total = lo + n + hi;
    if (total < kMinFloorColumns || n < lo || n < hi) continue;  // the peak of its neighbourhood only
    const double z = config_.ground_bin_m * ((bin - 1 + 0.5) * lo + (bin + 0.5) * n + (bin + 1 + 0.5) * hi) / total;
    if (layers_.has_floor_near(z) || (has_start_ground_ && std::abs(z - start_ground_z_) < kMinFloorSeparationM))
      continue;
    // The first storey found: the start ground becomes a floor too (until then one level, the plain grid).
    std::vector<double> floors{z};
    if (layers_.floors().empty() && has_start_ground_) floors.push_back(start_ground_z_);
    add_floors(floors);
    return;  // at most one per update; the histogram is unchanged, the next update() looks again
  }
}

void WorldModel::add_floors(const std::vector<double>& floors) {
  std::vector<CellBox> exhausted;
  for (const auto& [key, counts] : cells_)
    if (counts.exhausted) exhausted.push_back(cell_bounds(unpack_key(key)));
  bool changed = false;
  for (double z : floors) changed = layers_.add_floor(z) || changed;
  if (changed) rekey_cells(exhausted);
}

// Every voxel and frontier into the cell of the new layers. A cell keeps its exhausted verdict only when a
// cell with the very same bounds had it (a layer split by the new floor is judged again).
void WorldModel::rekey_cells(const std::vector<CellBox>& exhausted_before) {
  ++rekeys_;
  cells_.clear();
  cell_voxels_.clear();
  const double res = config_.voxel_size_m;
  for (uint32_t id = 0; id < voxels_.size(); ++id) {
    SurfaceVoxel& v = voxels_[id];
    const Eigen::Vector3f m = v.mean();
    const Eigen::Vector3d centre((std::floor(m.x() / res) + 0.5) * res, (std::floor(m.y() / res) + 0.5) * res,
                                 (std::floor(m.z() / res) + 0.5) * res);
    v.cell = cell_key(centre);
    cell_voxels_[v.cell].push_back(id);
    // Seen from its layer: the heights it was seen from overlap the layer (the extremes only are kept).
    const WorldModel::CellBox b = cell_bounds(unpack_key(v.cell));
    v.from_level = v.seen_from_z_max >= b.min.z() && v.seen_from_z_min < b.max.z();
    cells_[v.cell];
    count_voxel(v, +1);
  }
  columns_.for_each([&](int ix, int iy, const Column& c) {
    for (const GroundLevel& g : c.ground)
      if (g.frontier) count_frontier(ix, iy, g.z, +1);
  });
  for (auto& [key, counts] : cells_) {
    const CellBox b = cell_bounds(unpack_key(key));
    for (const CellBox& o : exhausted_before)
      if ((o.min - b.min).cwiseAbs().maxCoeff() < 1e-6 && (o.max - b.max).cwiseAbs().maxCoeff() < 1e-6)
        counts.exhausted = true;
  }
}

const std::vector<uint32_t>* WorldModel::cell_voxels(uint64_t cell) const {
  auto it = cell_voxels_.find(cell);
  return it == cell_voxels_.end() ? nullptr : &it->second;
}

void WorldModel::mark_exhausted(uint64_t cell) { cells_[cell].exhausted = true; }

void WorldModel::give_up_voxel(uint32_t id) {
  if (id >= voxels_.size()) return;
  SurfaceVoxel& v = voxels_[id];
  if (v.resolved()) return;
  count_voxel(v, -1);
  v.given_up = true;
  count_voxel(v, +1);
}

// A given-up frontier leaves its cell's count (it must not keep the cell exploring, docs/explore.md cause 5).
double WorldModel::frontier_depth_m() const {
  return config_.completion_rule == CompletionRule::kTargetVisits ? kFrontierDepthTargetVisitsM : kFrontierDepthM;
}

void WorldModel::give_up_frontier(uint64_t key) {
  if (!given_up_frontiers_.insert(key).second || !given_up_leave_cells()) return;
  const Index3 k = unpack_key(key);
  const Column* c = column(k.x, k.y);
  if (c == nullptr) return;
  for (const GroundLevel& g : c->ground) {
    if (!g.frontier || frontier_key(k.x, k.y, g.z) != key) continue;
    const double res = config_.column_size_m;
    --cells_[cell_key(Eigen::Vector3d((k.x + 0.5) * res, (k.y + 0.5) * res, g.z))].frontiers;
  }
}

bool WorldModel::frontier_live(uint64_t key) const {
  if (frontier_given_up(key)) return false;
  const Index3 k = unpack_key(key);
  const Column* c = column(k.x, k.y);
  if (c == nullptr) return false;
  for (const GroundLevel& g : c->ground)
    if (g.frontier && frontier_key(k.x, k.y, g.z) == key) return true;
  return false;
}

void WorldModel::count_frontier(int ix, int iy, float z, int sign) {
  if (given_up_leave_cells() && frontier_given_up(frontier_key(ix, iy, z))) return;
  const double res = config_.column_size_m;
  cells_[cell_key(Eigen::Vector3d((ix + 0.5) * res, (iy + 0.5) * res, z))].frontiers += sign;
}

uint64_t WorldModel::frontier_key(int ix, int iy, float z) const {
  return pack_key({ix, iy, static_cast<int>(std::floor(z / 0.5f))});
}

bool WorldModel::is_ground_voxel(const SurfaceVoxel& v) const {
  const Eigen::Vector3f m = v.mean();
  const double res = config_.column_size_m;
  const Column* c = column(static_cast<int>(std::floor(m.x() / res)), static_cast<int>(std::floor(m.y() / res)));
  if (c == nullptr) return false;
  const float tol = static_cast<float>(config_.ground_tolerance_m);
  for (const GroundLevel& g : c->ground) {
    if (v.z_max <= g.z + tol + 0.05f && v.z_min >= g.z - 0.6f) return true;
  }
  return false;
}

Index3 WorldModel::cell_index(const Eigen::Vector3d& p) const {
  return {static_cast<int>(std::floor(p.x() / config_.cell_size_xy_m)),
          static_cast<int>(std::floor(p.y() / config_.cell_size_xy_m)), layers_.layer(p.z())};
}

Eigen::Vector3d WorldModel::cell_center(const Index3& c) const {
  const CellBox b = cell_bounds(c);
  return 0.5 * (b.min + b.max);
}

WorldModel::CellBox WorldModel::cell_bounds(const Index3& c) const {
  const double s = config_.cell_size_xy_m;
  return {{c.x * s, c.y * s, layers_.layer_min(c.z)}, {(c.x + 1) * s, (c.y + 1) * s, layers_.layer_max(c.z)}};
}

}  // namespace muitare::explore
