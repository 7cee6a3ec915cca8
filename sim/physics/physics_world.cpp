#include "sim/physics/physics_world.hpp"

#include <ode/ode.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>

namespace muitare::sim {
namespace {

std::once_flag g_ode_init;
constexpr int kMaxContacts = 8;  // per geom pair: enough for stable resting (notes/ode.md)

double approach(double current, double target, double max_delta) {
  return current + std::clamp(target - current, -max_delta, max_delta);
}

}  // namespace

struct Robot {
  dBodyID body = nullptr;
  dJointID lmotor = nullptr, amotor = nullptr;
  std::vector<dGeomID> geoms;
  double target_v = 0, target_w = 0;
  VehicleState state;
};

struct PhysicsWorld::Impl {
  VehicleConfig vehicle;
  double dt = 0.01;
  dWorldID world = nullptr;
  dSpaceID space = nullptr;
  dJointGroupID contacts = nullptr;
  dTriMeshDataID mesh_data = nullptr;
  dGeomID mesh_geom = nullptr;
  std::vector<double> vertices;  // dGeomTriMeshDataBuildDouble keeps pointers: these outlive the data
  std::vector<dTriIndex> indices;
  std::vector<Robot> robots;
  uint64_t steps = 0;

  static void near_callback(void* data, dGeomID a, dGeomID b) {
    auto* self = static_cast<Impl*>(data);
    dBodyID ba = dGeomGetBody(a), bb = dGeomGetBody(b);
    if (ba && ba == bb) return;  // geoms of one chassis
    if (!ba && !bb) return;      // static-static
    dContact contact[kMaxContacts];
    const int n = dCollide(a, b, kMaxContacts, &contact[0].geom, sizeof(dContact));
    for (int i = 0; i < n; ++i) {
      contact[i].surface.mode = dContactSoftERP | dContactSoftCFM;
      contact[i].surface.mu = 0.0;  // frictionless skids: the motors do the driving
      contact[i].surface.soft_erp = 0.4;
      contact[i].surface.soft_cfm = 1e-4;
      if (std::abs(contact[i].geom.normal[2]) < 0.5) {
        for (auto& r : self->robots)
          if (r.body == ba || r.body == bb) r.state.touching_obstacle = true;
      }
      if (ba && bb) {  // two chassis: robots of one team pressing on each other (a metric, sim only)
        for (auto& r : self->robots)
          if (r.body == ba || r.body == bb) r.state.touching_robot = true;
      }
      dJointID j = dJointCreateContact(self->world, self->contacts, &contact[i]);
      dJointAttach(j, ba, bb);
    }
  }
};

PhysicsWorld::PhysicsWorld(const TriangleMesh& mesh, const VehicleConfig& vehicle, double dt_s)
    : impl_(std::make_unique<Impl>()) {
  std::call_once(g_ode_init, [] { dInitODE2(0); });
  impl_->vehicle = vehicle;
  impl_->dt = dt_s;
  impl_->world = dWorldCreate();
  dWorldSetGravity(impl_->world, 0, 0, -9.81);
  dWorldSetERP(impl_->world, 0.2);
  dWorldSetCFM(impl_->world, 1e-5);
  dWorldSetContactSurfaceLayer(impl_->world, 0.002);
  dWorldSetContactMaxCorrectingVel(impl_->world, 2.0);
  dWorldSetAutoDisableFlag(impl_->world, 0);
  dWorldSetQuickStepNumIterations(impl_->world, 30);
  impl_->space = dSimpleSpaceCreate(nullptr);  // few geoms; a fixed pair order keeps runs bit-identical
  impl_->contacts = dJointGroupCreate(0);

  impl_->vertices.reserve(mesh.vertices.size() * 3);
  for (const auto& v : mesh.vertices)
    for (int k = 0; k < 3; ++k) impl_->vertices.push_back(v[k]);
  impl_->indices.reserve(mesh.triangles.size() * 3);
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) impl_->indices.push_back(static_cast<dTriIndex>(t[k]));
  if (!mesh.triangles.empty()) {
    impl_->mesh_data = dGeomTriMeshDataCreate();
    dGeomTriMeshDataBuildDouble(impl_->mesh_data, impl_->vertices.data(), 3 * sizeof(double),
                                static_cast<int>(mesh.vertices.size()), impl_->indices.data(),
                                static_cast<int>(impl_->indices.size()), 3 * sizeof(dTriIndex));
    impl_->mesh_geom = dCreateTriMesh(impl_->space, impl_->mesh_data, nullptr, nullptr, nullptr);
  }
}

PhysicsWorld::~PhysicsWorld() {
  for (auto& r : impl_->robots) {
    for (dGeomID g : r.geoms) dGeomDestroy(g);
    dBodyDestroy(r.body);
  }
  if (impl_->mesh_geom) dGeomDestroy(impl_->mesh_geom);  // the geom before its data
  if (impl_->mesh_data) dGeomTriMeshDataDestroy(impl_->mesh_data);
  dJointGroupDestroy(impl_->contacts);
  dSpaceDestroy(impl_->space);
  dWorldDestroy(impl_->world);
}

int PhysicsWorld::add_robot(const Eigen::Vector3d& ground, double yaw) {
  Robot r;
  const VehicleShape& s = shape_;
  r.body = dBodyCreate(impl_->world);
  dBodySetPosition(r.body, ground.x(), ground.y(), ground.z() + s.base_height_m() + 0.01);
  dMass m;
  dMassSetBoxTotal(&m, s.mass_kg, s.length_m, s.width_m, s.body_height_m);
  dBodySetMass(r.body, &m);
  // Chassis box above the skids; four skid spheres at the corners.
  dGeomID box = dCreateBox(impl_->space, s.length_m, s.width_m, s.body_height_m);
  dGeomSetBody(box, r.body);
  dGeomSetOffsetPosition(box, 0, 0, 0.05);
  r.geoms.push_back(box);
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2) {
      dGeomID skid = dCreateSphere(impl_->space, s.skid_radius_m);
      dGeomSetBody(skid, r.body);
      dGeomSetOffsetPosition(skid, sx * (s.length_m / 2 - s.skid_radius_m), sy * (s.width_m / 2 - s.skid_radius_m),
                             s.skid_z_m);
      r.geoms.push_back(skid);
    }
  // Forward and lateral speed in the body frame; the lateral axis holds 0 so the robot does not slide.
  r.lmotor = dJointCreateLMotor(impl_->world, nullptr);
  dJointAttach(r.lmotor, r.body, nullptr);
  dJointSetLMotorNumAxes(r.lmotor, 2);
  dJointSetLMotorAxis(r.lmotor, 0, 1, 1, 0, 0);
  dJointSetLMotorAxis(r.lmotor, 1, 1, 0, 1, 0);
  const double fmax = 2.0 * s.mass_kg * 9.81;
  dJointSetLMotorParam(r.lmotor, dParamFMax, fmax);
  dJointSetLMotorParam(r.lmotor, dParamFMax2, fmax);
  r.amotor = dJointCreateAMotor(impl_->world, nullptr);
  dJointAttach(r.amotor, r.body, nullptr);
  dJointSetAMotorMode(r.amotor, dAMotorUser);
  dJointSetAMotorNumAxes(r.amotor, 1);
  dJointSetAMotorAxis(r.amotor, 0, 1, 0, 0, 1);
  dJointSetAMotorParam(r.amotor, dParamFMax, 100.0);
  // Rotate only now: ODE converts "relative" motor axes given in world coordinates into the body frame
  // when they are set, so they must be set while the body frame equals the world frame.
  dMatrix3 R;
  dRFromAxisAndAngle(R, 0, 0, 1, yaw);
  dBodySetRotation(r.body, R);
  impl_->robots.push_back(std::move(r));
  const int index = static_cast<int>(impl_->robots.size()) - 1;
  Robot& added = impl_->robots.back();
  added.state.T_W_base.translation() = Eigen::Vector3d(ground.x(), ground.y(), ground.z() + s.base_height_m() + 0.01);
  added.state.T_W_base.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return index;
}

void PhysicsWorld::set_command(int robot, double v, double w) {
  Robot& r = impl_->robots.at(robot);
  r.target_v = std::clamp(v, -impl_->vehicle.max_speed_mps, impl_->vehicle.max_speed_mps);
  r.target_w = std::clamp(w, -impl_->vehicle.max_yaw_rate_rps, impl_->vehicle.max_yaw_rate_rps);
}

void PhysicsWorld::step() {
  const double dt = impl_->dt;
  for (auto& r : impl_->robots) {
    r.state.commanded_forward_mps = approach(r.state.commanded_forward_mps, r.target_v, impl_->vehicle.max_accel_mps2 * dt);
    r.state.commanded_yaw_rate_rps =
        approach(r.state.commanded_yaw_rate_rps, r.target_w, impl_->vehicle.max_yaw_accel_rps2 * dt);
    dJointSetLMotorParam(r.lmotor, dParamVel, r.state.commanded_forward_mps);
    dJointSetLMotorParam(r.lmotor, dParamVel2, 0.0);
    dJointSetAMotorParam(r.amotor, dParamVel, r.state.commanded_yaw_rate_rps);
    r.state.touching_obstacle = false;
    r.state.touching_robot = false;
  }
  dSpaceCollide(impl_->space, impl_.get(), &Impl::near_callback);
  // QuickStep reorders constraint rows with ODE's global random generator: reseed it from this world's
  // step count so every run (and every world in one process) gets the same sequence.
  dRandSetSeed(static_cast<unsigned long>(++impl_->steps));
  dWorldQuickStep(impl_->world, dt);  // iterative solver: faster than the dense LCP, no LCP warnings
  dJointGroupEmpty(impl_->contacts);
  for (auto& r : impl_->robots) {
    const dReal* p = dBodyGetPosition(r.body);
    const dReal* q = dBodyGetQuaternion(r.body);
    const dReal* v = dBodyGetLinearVel(r.body);
    r.state.T_W_base.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
    r.state.T_W_base.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
    r.state.linear_velocity_W = Eigen::Vector3d(v[0], v[1], v[2]);
  }
}

const VehicleState& PhysicsWorld::state(int robot) const { return impl_->robots.at(robot).state; }
int PhysicsWorld::robot_count() const { return static_cast<int>(impl_->robots.size()); }

}  // namespace muitare::sim
