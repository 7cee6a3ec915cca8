// The merged map of a run as map.ply and map.pcd: points in the frame of the largest sub-map, coloured
// by the agent they came from (the server's Server::largest_submap_points gives them).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace muitare::server {

struct AgentMapPoint {
  Eigen::Vector3f p;
  int agent = 1;  // node id (1-based), picks the colour
};

// Writes DIR/map.ply and DIR/map.pcd; returns the problems met (empty when both were written).
std::vector<std::string> write_map_files(const std::string& dir, const std::vector<AgentMapPoint>& points);

}  // namespace muitare::server
