// ODE dynamics: the static world as one trimesh, each robot a single rigid chassis on frictionless skids,
// driven by motors (LMotor forward/lateral in the body frame, AMotor yaw) that track the commanded speed
// after the vehicle's own acceleration limits. Model chosen from ../shared/notes/ode.md (stable on 15
// degree slopes and garage ramps, about 16 us per step for 3 robots).
#pragma once

#include "sim/scenario_config.hpp"
#include "sim/world/triangle_mesh.hpp"

#include <Eigen/Geometry>

#include <memory>
#include <vector>

namespace muitare::sim {

// Chassis dimensions (base frame: x forward, y left, z up, origin at the chassis centre of mass).
struct VehicleShape {
  double length_m = 0.9;
  double width_m = 0.6;
  double body_height_m = 0.35;
  double skid_radius_m = 0.12;
  double skid_z_m = -0.15;          // skid centres below the base origin
  double mass_kg = 40.0;
  double base_height_m() const { return -skid_z_m + skid_radius_m; }  // base origin above flat ground
};

struct VehicleState {
  Eigen::Isometry3d T_W_base = Eigen::Isometry3d::Identity();
  Eigen::Vector3d linear_velocity_W = Eigen::Vector3d::Zero();
  double commanded_forward_mps = 0, commanded_yaw_rate_rps = 0;  // after the acceleration limits
  bool touching_obstacle = false;  // a contact with a near-horizontal normal this step (wall, robot)
  bool touching_robot = false;     // a contact with another robot's chassis this step (any normal)
};

class PhysicsWorld {
 public:
  PhysicsWorld(const TriangleMesh& static_mesh, const VehicleConfig& vehicle, double dt_s);
  ~PhysicsWorld();
  PhysicsWorld(const PhysicsWorld&) = delete;
  PhysicsWorld& operator=(const PhysicsWorld&) = delete;

  // Adds a robot resting on the ground at (x, y, ground_z) with heading yaw; returns its index.
  int add_robot(const Eigen::Vector3d& ground_point, double yaw_rad);
  void set_command(int robot, double forward_mps, double yaw_rate_rps);
  void step();

  const VehicleShape& shape() const { return shape_; }
  const VehicleState& state(int robot) const;
  int robot_count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  VehicleShape shape_;
};

}  // namespace muitare::sim
