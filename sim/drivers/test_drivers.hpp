// Test drivers that stand in for the firmware's follower before the planner exists. Pure: observation
// in, velocity command out.
#pragma once

#include "shared/core/geometry.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <random>
#include <vector>

namespace muitare::sim {

struct VelocityCommand {
  double forward_mps = 0;
  double yaw_rate_rps = 0;
};

// Wanders: drives forward, turns away from lidar returns in the frontal sector, picks a new random
// turn direction now and then. Uses only the robot's own lidar points (sensor frame).
class WanderDriver {
 public:
  WanderDriver(uint64_t seed, double cruise_mps = 1.5) : rng_(seed), cruise_(cruise_mps) {}
  // Feed the points of the latest complete revolution (or nothing between revolutions); returns the
  // command to hold until the next call.
  VelocityCommand update(const std::vector<LidarPoint>& points, double dt_s);

 private:
  std::mt19937_64 rng_;
  double cruise_;
  double front_clear_m_ = 100, left_clear_m_ = 100, right_clear_m_ = 100;
  double turn_sign_ = 1, turn_time_s_ = 0, wobble_ = 0, wobble_time_s_ = 0;
};

// Follows waypoints (x, y in the frame of the pose given) by pure pursuit.
class WaypointDriver {
 public:
  WaypointDriver(std::vector<Eigen::Vector2d> waypoints, double speed_mps, double reach_m = 1.0)
      : waypoints_(std::move(waypoints)), speed_(speed_mps), reach_(reach_m) {}
  VelocityCommand update(const Eigen::Vector2d& position, double yaw_rad);
  bool done() const { return next_ >= waypoints_.size(); }
  size_t next_index() const { return next_; }

 private:
  std::vector<Eigen::Vector2d> waypoints_;
  double speed_, reach_;
  size_t next_ = 0;
};

}  // namespace muitare::sim
