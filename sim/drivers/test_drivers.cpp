#include "sim/drivers/test_drivers.hpp"

#include <algorithm>
#include <cmath>

namespace muitare::sim {

VelocityCommand WanderDriver::update(const std::vector<LidarPoint>& points, double dt) {
  // Clearances per sector from returns at body height (ignore ground and overhead), once per full scan.
  if (!points.empty()) {
    front_clear_m_ = left_clear_m_ = right_clear_m_ = 100;
    for (const auto& p : points) {
      if (p.z < -0.35 || p.z > 0.6) continue;
      const double a = std::atan2(p.y, p.x), r = std::hypot(p.x, p.y);
      if (std::abs(a) < 0.5)
        front_clear_m_ = std::min(front_clear_m_, r);
      else if (a >= 0.5 && a < 1.6)
        left_clear_m_ = std::min(left_clear_m_, r);
      else if (a <= -0.5 && a > -1.6)
        right_clear_m_ = std::min(right_clear_m_, r);
    }
  }
  std::uniform_real_distribution<double> u(0, 1);
  VelocityCommand cmd;
  if (turn_time_s_ > 0) {
    turn_time_s_ -= dt;
    cmd.forward_mps = 0.0;
    cmd.yaw_rate_rps = 1.0 * turn_sign_;
    return cmd;
  }
  if (front_clear_m_ < 1.6) {
    turn_sign_ = left_clear_m_ > right_clear_m_ ? 1.0 : -1.0;
    turn_time_s_ = 0.6 + u(rng_) * 1.2;
    cmd.yaw_rate_rps = turn_sign_;
    return cmd;
  }
  wobble_time_s_ -= dt;
  if (wobble_time_s_ <= 0) {
    wobble_ = (u(rng_) - 0.5) * 0.6;
    wobble_time_s_ = 1.0 + 3.0 * u(rng_);
  }
  cmd.forward_mps = std::min(cruise_, 0.5 * (front_clear_m_ - 1.0));
  cmd.yaw_rate_rps = wobble_ + 0.15 * std::clamp(left_clear_m_ - right_clear_m_, -3.0, 3.0) / 3.0;
  return cmd;
}

VelocityCommand WaypointDriver::update(const Eigen::Vector2d& p, double yaw) {
  while (next_ < waypoints_.size() && (waypoints_[next_] - p).norm() < reach_) ++next_;
  if (done()) return {};
  const Eigen::Vector2d d = waypoints_[next_] - p;
  double err = std::atan2(d.y(), d.x()) - yaw;
  err = std::atan2(std::sin(err), std::cos(err));
  VelocityCommand cmd;
  cmd.yaw_rate_rps = std::clamp(2.0 * err, -1.5, 1.5);
  cmd.forward_mps = std::abs(err) > 0.8 ? 0.0 : speed_ * std::cos(err);
  return cmd;
}

}  // namespace muitare::sim
