#include "server/explore/graph/keep_out.hpp"

#include <algorithm>
#include <cmath>

#include "server/explore/world/voxel_key.hpp"

namespace muitare::explore {

int ScopedEdgeCosts::penalize_node(int node, float penalty_m) {
  if (node < 0 || node >= graph_.size() || !(penalty_m > 0)) return 0;
  int n = 0;
  // The roadmap is small (one node per 6 m patch): every edge is looked at.
  for (size_t e = 0; e < graph_.targets.size(); ++e) {
    if (graph_.targets[e] != node) continue;
    add(static_cast<int>(e), penalty_m);
    ++n;
  }
  return n;
}

void ScopedEdgeCosts::undo() {
  for (auto it = saved_.rbegin(); it != saved_.rend(); ++it) graph_.costs[it->first] = it->second;
  saved_.clear();
}

bool ScopedEdgeCosts::column_range(const NavGraph& nav, const KeepOutDisc& disc, int margin, int* cx0, int* cx1,
                                   int* cy0, int* cy1) {
  if (!disc.centre.allFinite() || !(disc.radius_m >= 0) || !(nav.res > 0)) return false;
  const double r = disc.radius_m;
  if (!grid_index(disc.centre.x() - r, nav.res, cx0) || !grid_index(disc.centre.x() + r, nav.res, cx1) ||
      !grid_index(disc.centre.y() - r, nav.res, cy0) || !grid_index(disc.centre.y() + r, nav.res, cy1))
    return false;
  *cx0 -= margin, *cy0 -= margin, *cx1 += margin, *cy1 += margin;
  return true;
}

bool segment_enters(const KeepOutDisc& disc, const Eigen::Vector3f& a, const Eigen::Vector3f& b, float inset_m) {
  const Eigen::Vector2f d = (b - a).head<2>();
  const float len2 = d.squaredNorm();
  float t = 0;
  if (len2 > 0) t = std::clamp((disc.centre - a).head<2>().dot(d) / len2, 0.0f, 1.0f);
  KeepOutDisc judged = disc;
  judged.radius_m = std::max(0.0f, disc.radius_m - std::max(0.0f, inset_m));
  return judged.contains(a + t * (b - a));
}

}  // namespace muitare::explore
