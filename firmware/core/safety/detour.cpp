#include "firmware/core/safety/detour.hpp"

#include "firmware/core/fw_math.hpp"

namespace muitare::firmware {
namespace {
constexpr float kObstacleDepthM = 1.0f;  // assumed depth of what is in the way (a robot is 0.9 m long)
// Lateral offsets tried, nearest first, left before right. (10 cm steps from 0.6 m were tried: they find
// more gaps but also tight ones the pure-pursuit legs then clip, and the box test no longer got round.)
constexpr float kOffsetsM[] = {0.8f, -0.8f, 1.0f, -1.0f, 1.2f, -1.2f};
}  // namespace

bool polyline_clear(const ObstaclePoint* pts, size_t n, const float* x, const float* y, size_t m, float w) {
  const float w2 = w * w;
  for (size_t k = 0; k + 1 < m; ++k) {
    const float ax = x[k], ay = y[k], dx = x[k + 1] - ax, dy = y[k + 1] - ay;
    const float len2 = dx * dx + dy * dy;
    for (size_t i = 0; i < n; ++i) {
      const float px = pts[i].x - ax, py = pts[i].y - ay;
      float t = len2 > 1e-9f ? (px * dx + py * dy) / len2 : 0.0f;
      t = fmath::clamp(t, 0.0f, 1.0f);
      const float ex = px - t * dx, ey = py - t * dy;
      if (ex * ex + ey * ey <= w2) return false;
    }
  }
  return true;
}

DetourPlan plan_detour(const ObstaclePoint* pts, size_t n, const Pose2f& pose, float obstacle_m, const Waypoint& rejoin,
                       const SafetyConfig& cfg) {
  DetourPlan out;
  if (!fmath::is_finite(obstacle_m) || !fmath::is_finite(rejoin.x) || !fmath::is_finite(rejoin.y)) return out;
  float s, c;
  fmath::sincos(pose.yaw, s, c);
  const float w = cfg.half_width_m + cfg.side_margin_m;
  const float a1 = fmath::max(0.2f, obstacle_m - 0.7f);
  const float a2 = obstacle_m + kObstacleDepthM + 2.0f * cfg.rear_m;
  for (float o : kOffsetsM) {
    const float x[4] = {pose.x, pose.x + c * a1 - s * o, pose.x + c * a2 - s * o, rejoin.x};
    const float y[4] = {pose.y, pose.y + s * a1 + c * o, pose.y + s * a2 + c * o, rejoin.y};
    // The rejoin point must lie beyond the obstacle, not back at it.
    const float along = c * (rejoin.x - pose.x) + s * (rejoin.y - pose.y);
    const size_t m = along > a2 ? 4 : 3;
    if (!polyline_clear(pts, n, x, y, m, w)) continue;
    out.found = true;
    out.offset_m = o;
    out.w1 = Waypoint{x[1], y[1], 0.0f};
    out.w2 = Waypoint{x[2], y[2], 0.0f};
    return out;
  }
  return out;
}

}  // namespace muitare::firmware
