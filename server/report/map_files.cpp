#include "server/report/map_files.hpp"

#include "server/report/cloud_io.hpp"

namespace muitare::server {

std::vector<std::string> write_map_files(const std::string& dir, const std::vector<AgentMapPoint>& points) {
  std::vector<ColouredPoint> cloud;
  cloud.reserve(points.size());
  for (const AgentMapPoint& mp : points) {
    ColouredPoint c;
    c.p = mp.p;
    palette_colour(static_cast<size_t>(mp.agent > 0 ? mp.agent - 1 : 0), c.r, c.g, c.b);
    cloud.push_back(c);
  }
  std::vector<std::string> problems;
  if (auto e = write_ply(dir + "/map.ply", cloud); !e.empty()) problems.push_back(e);
  if (auto e = write_pcd(dir + "/map.pcd", cloud); !e.empty()) problems.push_back(e);
  return problems;
}

}  // namespace muitare::server
