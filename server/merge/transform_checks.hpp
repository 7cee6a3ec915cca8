// Plausibility figures of a candidate relative transform T_Aa_Ab between two ground robots' odometry
// frames, each a pure function of values (no engine state). The engine's merge gates use them:
//  - gravity: both odometry frames are levelled by the IMU attitude, so a true T turns only about z;
//  - observability: ICP between two plain walls (the garage's side strips, a corridor) aligns well but
//    leaves the direction along them free; the information matrix says so;
//  - height agreement: every pair of a matched sequence implies its own T; their z must agree (the
//    odometry's height is good to a few cm), which Scan Context (heights relative to the sensor) cannot see.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace muitare::server::merge {

// Angle between T's z axis and z (radians): the roll/pitch part of T.
double tilt_rad(const Eigen::Isometry3d& T);

// Horizontal observability of an ICP alignment: the smallest over the largest eigenvalue of the xy block
// of the translational information (H ordered rotation xyz, translation xyz, as IcpResult::information).
// 1 = every horizontal direction equally constrained, 0 = one horizontal direction free (two parallel
// walls), 0 also for a zero / non-finite matrix.
double horizontal_observability(const Eigen::Matrix<double, 6, 6>& information);

// Largest deviation (metres) of the pairs' implied heights (z of each T) from their median; 0 when empty.
double height_spread_m(const std::vector<Eigen::Isometry3d>& pair_T);

}  // namespace muitare::server::merge
