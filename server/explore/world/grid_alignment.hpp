// Which way the planner's grid should face. Walls that run at an angle to a 1 m column grid smear over
// two or three columns per row and close 1.8 m doors (no column in the opening is free); aligned with the
// walls the same doors stay open. Man-made spaces are mostly rectilinear (Manhattan world), so one yaw
// fits most walls: the one that makes the wall points' x and y histograms sharpest.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <span>

namespace muitare::explore {

// The yaw (radians, in [0, pi/2)) of the dominant wall direction in M seen in one scan: points 1-20 m
// from the sensor, from 0.5 m below to 1 m above it. Empty when fewer than min_points such points exist.
std::optional<double> dominant_wall_yaw(const Eigen::Isometry3d& T_M_S, std::span<const Eigen::Vector3f> points_S,
                                        int min_points = 60);

}  // namespace muitare::explore
