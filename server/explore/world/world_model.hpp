// The world model of one sub-map, grown from scans (values in M):
//  - surface voxels with a coverage flag (TARE's "covered surface": seen from within coverage_range_m);
//  - ground columns: per xy column a list of height bins, from which the traversable ground levels of a
//    multi-level world follow (a surface with clearance_m free above it); several per column (garage floors);
//  - ground frontiers: traversable ground next to columns never observed at that height (occupancy boundary);
//  - per subspace cell (10 x 10 x 5 m) the counts the cell status derives from.
// Why columns of height bins and not OctoMap: a ground robot needs the surface height and the free height
// above it, which a sorted bin list per column gives directly, and insertion is one hash lookup per point
// (no ray casting), which keeps keyframe replay on a merge fast (figures in docs/explore.md).
// Storage is flat (tiled grids, open addressing; see tiled_grid.hpp) and update() works only on what the
// scans touched; it logs the columns it changed for the incremental traversability graph.
#pragma once

#include <Eigen/Geometry>
#include <span>
#include <map>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "server/explore/explore_config.hpp"
#include "server/explore/world/flat_key_map.hpp"
#include "server/explore/world/floor_layers.hpp"
#include "server/explore/world/tiled_grid.hpp"
#include "server/explore/world/voxel_key.hpp"

namespace muitare::explore {

class WorldModel {
 public:
  struct ZBin {
    int iz = 0;          // floor(z / ground_bin_m)
    float z_min = 0, z_max = 0;
    float x_min = 0, x_max = 0, y_min = 0, y_max = 0;  // extent of its points in the column (footprint)
    uint32_t count = 0;
    uint32_t near_count = 0;  // of them, seen from within obstacle_range_m (see recompute_ground)
    uint32_t floor_scans_at_hit = 0;  // the column's floor_scans when a point last fell in this bin
  };
  struct GroundLevel {
    float z = 0;                 // surface height, metres in M
    bool frontier = false;       // next to a column never observed at this height
    bool near_obstacle = false;  // a neighbouring column has an obstacle within the clearance band
    // Footprint: where in the column the robot's centre best stands (offset from the column centre, metres)
    // and whether it keeps robot_radius_m from every obstacle there (false: too tight, not entered).
    float offset_x = 0, offset_y = 0;
    bool fits = true;
    bool operator==(const GroundLevel&) const = default;
  };
  struct Column {
    std::vector<ZBin> bins;             // sorted by iz
    std::vector<GroundLevel> ground;    // sorted by z
    float fill_z = 0;                   // ground assumed under a passing sensor (blind zone)
    bool has_fill = false;
    bool dirty = false;                 // bins or fill changed since the last update()
    bool logged = false;                // in the change log (take_changed_columns)
    uint32_t flags_stamp = 0;           // update() that last recomputed its flags (dedupe)
    uint32_t floor_scans = 0;           // scans that hit the floor in this column (stale_obstacle_scans)
    uint32_t last_floor_scan = 0;       // the last of them (scan number, from 1)
  };
  struct ColumnIndex {
    int ix = 0, iy = 0;
  };
  struct SurfaceVoxel {
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();  // of the points, for the mean
    float z_min = 0, z_max = 0;
    uint32_t count = 0;
    bool covered = false;
    bool given_up = false;  // a viewpoint the agent stood at should have seen it, yet it is not covered
    // Seen from ground in its own cell's layer (a robot on that floor): only such voxels count in the cell's
    // status, so a floor seen from below (its slab's underside) or above is not explored from there.
    bool from_level = false;
    float seen_from_z_min = 0, seen_from_z_max = 0;  // ground heights of the scans that saw it
    uint64_t cell = 0;      // subspace cell key
    bool resolved() const { return covered || given_up; }
    Eigen::Vector3f mean() const { return sum / static_cast<float>(count); }
  };
  struct CellCounts {
    int surface = 0;     // surface voxels in the cell seen from its own floor (SurfaceVoxel::from_level)
    int uncovered = 0;   // ... not yet covered (nor given up)
    int frontiers = 0;   // ground frontiers in the cell (not given up, with kTargetVisits)
    bool exhausted = false;  // a local planner found nothing it can cover here: explored from now on
  };

  explicit WorldModel(const ExploreConfig& config);
  static constexpr int kHeightHistogramBins = 60;  // 3 m of 5 cm bins

  // Points of the next scans within a small cylinder above these ground points are dropped: the other
  // robots of the team, which are not part of the map (their bodies would read as obstacles or ground).
  void set_exclusions(std::vector<Eigen::Vector3f> ground_points_M) { exclusion_centres_ = std::move(ground_points_M); }
  // The sensor's height above its ground, measured from the scans (config sensor_height_m until then).
  double sensor_height_m() const { return sensor_height_m_; }

  // Insert one scan. Returns the number of points dropped (not finite, out of range, out of key range).
  size_t add_scan(const Eigen::Isometry3d& T_M_S, std::span<const Eigen::Vector3f> points_S);
  // Apply pending changes: ground levels of touched columns, frontier flags around them, cell counts.
  void update();

  const Column* column(int ix, int iy) const { return columns_.find(ix, iy); }
  // f(ix, iy, const Column&) for every column with an observation, in a deterministic order.
  template <class F>
  void for_each_column(F&& f) const { columns_.for_each(f); }
  size_t column_count() const { return columns_.size(); }
  // The columns update() changed (bins, fill, ground levels or their flags) since the last call, each once,
  // in a deterministic order; clears the log. For one incremental consumer (IncrementalNavGraph).
  std::vector<ColumnIndex> take_changed_columns();
  const std::vector<SurfaceVoxel>& voxels() const { return voxels_; }
  const std::vector<uint32_t>* cell_voxels(uint64_t cell) const;
  const std::unordered_map<uint64_t, CellCounts>& cells() const { return cells_; }
  void mark_exhausted(uint64_t cell);
  // The planner's visibility model said an agent's current position sees these, yet they stay uncovered
  // (occluded in reality, or never observable): stop planning for them, so that no agent waits for them.
  void give_up_voxel(uint32_t id);
  void give_up_frontier(uint64_t frontier_key);  // with kTargetVisits it also leaves its cell's frontier count
  // Whether a ground level with this frontier key is a frontier now and not given up.
  bool frontier_live(uint64_t frontier_key) const;
  bool frontier_given_up(uint64_t frontier_key) const { return given_up_frontiers_.count(frontier_key) != 0; }
  uint64_t frontier_key(int ix, int iy, float z) const;

  // Whether the robot's footprint (robot_radius_m) fits with its centre at (x, y) on ground at height z: no
  // obstacle in the clearance band within the radius (points' extents in the columns around). True when
  // robot_radius_m is 0.
  bool footprint_fits(float x, float y, float z) const;
  // Whether a voxel is the ground surface of its column (ground does not occlude and is not an obstacle).
  bool is_ground_voxel(const SurfaceVoxel& v) const;
  // Whether a column has any observation in [z - below, z + above].
  static bool observed_near(const Column* c, float z, float below, float above);

  // Subspace cells: cell_size_xy_m squares in xy; in z the layers of FloorLayers (aligned to the floors
  // found in the ground, see floor_layers.hpp), so one cell never holds the ground of two floors. A cell key
  // changes when a floor is added (cells are re-keyed then; floors() grows).
  struct CellBox {
    Eigen::Vector3d min, max;  // metres, [min, max)
  };
  Index3 cell_index(const Eigen::Vector3d& p) const;
  uint64_t cell_key(const Eigen::Vector3d& p) const { return pack_key(cell_index(p)); }
  Eigen::Vector3d cell_center(const Index3& c) const;
  CellBox cell_bounds(const Index3& c) const;
  // Whether a cell is in the layer of ground at height ground_z (an agent standing there is on its floor).
  bool cell_at_ground_level(uint64_t cell, double ground_z) const {
    return unpack_key(cell).z == layers_.layer(ground_z);
  }
  // The floors found so far (ground heights in M, sorted): none in a one-level world (the cell layers are
  // then the plain cell_size_z_m grid); once a height at which many columns hold ground with other ground
  // above or below it (a storey) is found, that and the ground under the first scan, and so on.
  const std::vector<double>& floors() const { return layers_.floors(); }
  // How often the cells were re-keyed because a floor was added.
  int cell_rekeys() const { return rekeys_; }
  size_t covered_voxels() const { return covered_count_; }
  const ExploreConfig& config() const { return config_; }

 private:
  // floor_hit: the point lies on the floor the scanning robot stands on (within ground_tolerance_m).
  void insert_ground_point(int ix, int iy, const Eigen::Vector3f& p, bool near, bool floor_hit);
  // Whether later floor hits in its column have made a bin stale (see stale_obstacle_scans).
  bool stale(const Column& c, const ZBin& b) const;
  void place_footprint(int ix, int iy, GroundLevel& g) const;
  // Whether a bin is an obstacle for a robot on ground at ground_z: it reaches above a step and starts
  // below the clearance (the band the footprint and the obstacle flag look at).
  bool blocks(const ZBin& b, float ground_z) const;
  void insert_surface_point(const Eigen::Vector3f& p, float range, float scan_ground_z);
  // A voxel's contribution to its cell's counts, to apply a change to it as the difference.
  void count_voxel(const SurfaceVoxel& v, int sign);
  // A frontier flag's contribution to its cell's count (given-up frontiers do not count with kTargetVisits;
  // with the session-4 rule they still do, as measured then).
  void count_frontier(int ix, int iy, float z, int sign);
  bool given_up_leave_cells() const { return config_.completion_rule == CompletionRule::kTargetVisits; }
  double frontier_depth_m() const;
  void recompute_ground(Column& c) const;
  void recompute_flags(int ix, int iy, Column& c);
  void mark_dirty(int ix, int iy, Column& c);
  void log_change(int ix, int iy, Column& c);

  bool excluded(const Eigen::Vector3f& p) const;
  // Floors: the ground levels of multi-level columns per height bin (kept in update()), a new floor from it.
  void count_levels(const Column& c, int sign);
  void detect_floors();
  void add_floors(const std::vector<double>& floors);
  void rekey_cells(const std::vector<CellBox>& exhausted_before);

  ExploreConfig config_;
  double sensor_height_m_;
  int measured_scans_ = 0;
  uint32_t scans_ = 0;  // scans inserted (numbers the floor hits)
  std::vector<Eigen::Vector3f> exclusion_centres_;
  TiledGrid<Column> columns_;
  std::vector<ColumnIndex> dirty_;
  std::vector<ColumnIndex> changed_;
  uint32_t update_count_ = 0;
  std::vector<SurfaceVoxel> voxels_;
  FlatKeyMap voxel_index_{1 << 14};
  std::unordered_map<uint64_t, std::vector<uint32_t>> cell_voxels_;
  std::unordered_map<uint64_t, CellCounts> cells_;
  std::unordered_set<uint64_t> given_up_frontiers_;
  size_t covered_count_ = 0;
  FloorLayers layers_;
  double start_ground_z_ = 0;  // ground under the first scan
  bool has_start_ground_ = false;
  std::map<int, int> level_histogram_;  // ground-level bin (ground_bin_m) -> multi-level columns with a level there
  int rekeys_ = 0;
};

}  // namespace muitare::explore
