// Point cloud files: binary little-endian PLY and binary PCD v0.7 (the formats PCL, CloudCompare and
// MeshLab read). Writers report failure instead of throwing so a report can say what it could not write.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace muitare::server {

struct ColouredPoint {
  Eigen::Vector3f p;
  uint8_t r = 200, g = 200, b = 200;
};

// Returns an empty string on success, otherwise the reason.
std::string write_ply(const std::string& path, const std::vector<ColouredPoint>& points);
std::string write_pcd(const std::string& path, const std::vector<ColouredPoint>& points);

// A distinct, readable colour per index (agents, sub-maps).
void palette_colour(size_t index, uint8_t& r, uint8_t& g, uint8_t& b);

}  // namespace muitare::server
