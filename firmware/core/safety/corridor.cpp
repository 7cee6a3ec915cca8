#include "firmware/core/safety/corridor.hpp"

#include "firmware/core/fw_math.hpp"

namespace muitare::firmware {
namespace {
constexpr float kStraightCurvature = 0.02f;  // 1/m: below, the arc is taken as straight (0.1 m off at 3 m)
constexpr float kMinApproachMps = 0.1f;      // slowest approach speed; below it the cap is zero
}  // namespace

Clearance corridor_clearance(const ObstaclePoint* pts, size_t n, const Pose2f& T_A_B, float k, const SafetyConfig& cfg) {
  Clearance out;
  out.ahead_m = cfg.look_m;
  out.behind_m = cfg.look_m;
  float s, c;
  fmath::sincos(T_A_B.yaw, s, c);
  const float w = cfg.half_width_m + cfg.side_margin_m;
  const float reach = cfg.front_m + cfg.look_m;  // along the arc from the base origin
  const float reach2 = (reach + w) * (reach + w);
  const bool straight = !(fmath::abs(k) >= kStraightCurvature);  // NaN: straight
  const float Rm = straight ? 0.0f : 1.0f / fmath::abs(k);
  const float side = k > 0.0f ? 1.0f : -1.0f;
  for (size_t i = 0; i < n; ++i) {
    const float dx = pts[i].x - T_A_B.x, dy = pts[i].y - T_A_B.y;
    const float lx = c * dx + s * dy, ly = -s * dx + c * dy;
    if (lx * lx + ly * ly > reach2) continue;
    // Behind: straight strip from the rear bumper.
    if (lx < -cfg.rear_m + 0.05f) {
      if (fmath::abs(ly) <= w) out.behind_m = fmath::min(out.behind_m, fmath::max(0.0f, -lx - cfg.rear_m));
      continue;
    }
    if (!(lx > 0.0f)) continue;
    float along;
    if (straight) {
      if (fmath::abs(ly) > w) continue;
      along = lx;
    } else {
      // Arc about the centre (0, R) in B, mirrored so the turn is to the left: distance from the arc
      // |rho - R|, arc length R * theta from the base origin.
      const float ym = side * ly;
      const float ry = ym - Rm;
      const float rho = fmath::sqrt(lx * lx + ry * ry);
      if (fmath::abs(rho - Rm) > w) continue;
      const float theta = fmath::atan2(lx, Rm - ym);
      if (!(theta > 0.0f)) continue;
      along = Rm * theta;
      if (along > reach) continue;
    }
    if (along < cfg.front_m - 0.05f) continue;  // beside the body: not in the way of forward motion
    ++out.ahead_points;
    out.ahead_m = fmath::min(out.ahead_m, fmath::max(0.0f, along - cfg.front_m));
  }
  return out;
}

float stopping_speed(float clearance, const SafetyConfig& cfg, float a) {
  const float d = clearance - cfg.stop_gap_m;
  if (!(d > 0.0f) || !(a > 0.0f)) return 0.0f;
  const float ar = a * cfg.reaction_s;
  const float v = -ar + fmath::sqrt(ar * ar + 2.0f * a * d);
  // Below creep speed the approach would only ever crawl closer (v shrinks with d): stop there, 2-3 cm
  // short of the gap, so "held" is a clear state.
  return v >= kMinApproachMps ? v : 0.0f;
}

}  // namespace muitare::firmware
