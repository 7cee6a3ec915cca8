// Scan Context (Kim & Kim, IROS 2018) for a 16-channel lidar on a ground robot: a polar grid of rings x
// sectors around the sensor holding the maximum point height per cell, a rotation-invariant ring key
// (mean of each ring) for k-d tree retrieval, and a distance that searches the yaw by column shift.
// Pure: points in, descriptor out.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace muitare::server::merge {

struct ScanContextConfig {
  int rings = 20;                // radial bins (ring key dimension)
  int sectors = 60;              // azimuth bins, 6 degrees each: yaw resolution of the descriptor
  double max_range_m = 30.0;     // points beyond are ignored (16-channel returns are sparse farther out)
  double height_offset_m = 2.0;  // added to z so that ground points (below a ~0.5 m sensor) count as > 0
};

struct ScanContext {
  int rings = 0, sectors = 0;
  std::vector<float> cells;     // rings x sectors, ring-major; 0 = empty cell
  std::vector<float> ring_key;  // mean height per ring (rotation invariant)
  bool empty() const { return cells.empty(); }
};

// Points in the sensor frame S (x forward, z up). Non-finite points are ignored.
ScanContext make_scan_context(const std::vector<Eigen::Vector3f>& points_S, const ScanContextConfig& config);

struct ScanContextMatch {
  double distance = 1.0;  // 1 - mean cosine similarity of the non-empty sector columns, in [0, 1]
  int shift = 0;          // sectors: query column s matches candidate column (s + shift) mod sectors
  double yaw_rad = 0;     // yaw of T_candidate_query (the query sensor frame into the candidate's)
};

// Best column shift of candidate against query. search_window < 0 searches all shifts; otherwise only
// shifts within +-search_window sectors of prior_shift (used when a transform estimate already exists).
ScanContextMatch compare(const ScanContext& query, const ScanContext& candidate, int prior_shift = 0,
                         int search_window = -1);

}  // namespace muitare::server::merge
