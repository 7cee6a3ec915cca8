// Free-space consistency of a candidate transform: overlay one segment's scans on the other's through
// T_Aa_Ab and count the points that land where the other segment's lidar saw through (free space). A true
// overlap puts walls on walls; an alias (the garage's repeated floors, its half-turn-symmetric ends) puts
// the parts that differ (a ramp, the deck's pillars, a parked car, an open side) into space the other
// agent observed empty. It looks at everything both segments have scanned, not only the matched
// keyframes, so it can refute a transform that every descriptor and the ICP of the overlap accept.
// Pure: scans and a transform in, counts out. Only points at the height of vertical structure (between
// min_height_m and max_height_m in the sensor frame) are used: floor and ceiling returns lie on grazing
// rays, whose free space is within a voxel of the surface everywhere.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace muitare::server::merge {

struct ScanRef {
  const Eigen::Isometry3d* T_A_S = nullptr;              // sensor in its segment's frame
  const std::vector<Eigen::Vector3f>* points_S = nullptr;  // points in the sensor frame
};

struct FreeSpaceConfig {
  double voxel_m = 0.5;          // occupancy grid of the observing side
  double ray_voxel_m = 1.0;      // points thinned to this before casting (free space needs few rays)
  double max_range_m = 20.0;     // longer rays are sparse and drift-prone: not used
  double surface_margin_m = 0.75;  // free space ends this short of each hit (surface noise, small T error)
  double min_height_m = -0.4;    // points used: this far below ...
  double max_height_m = 1.2;     // ... to this far above the sensor
  double neighbourhood_m = 15.0;  // observing scans farther than this from every overlaid scan are skipped
  int max_scans = 30;            // per side, evenly strided (bounds the cost)
};

struct FreeSpaceResult {
  int observed = 0;    // overlaid points that fell in a voxel the observing side saw (free or occupied)
  int supported = 0;   // ... in an occupied voxel
  int violations = 0;  // ... in a voxel seen only as free: the transform contradicts the observation
  double violation_share() const { return observed > 0 ? static_cast<double>(violations) / observed : 0.0; }
};

// Points of `overlaid` (frame A_b) mapped through T_Aa_Ab into the free space observed by `observer`
// (frame A_a).
FreeSpaceResult check_free_space(const std::vector<ScanRef>& observer, const std::vector<ScanRef>& overlaid,
                                 const Eigen::Isometry3d& T_Aa_Ab, const FreeSpaceConfig& config);

// Both ways (b onto a's free space and a onto b's), summed.
FreeSpaceResult check_free_space_both(const std::vector<ScanRef>& a, const std::vector<ScanRef>& b,
                                      const Eigen::Isometry3d& T_Aa_Ab, const FreeSpaceConfig& config);

}  // namespace muitare::server::merge
