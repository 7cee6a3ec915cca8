#include "sim/hil/simulated_hardware.hpp"

#include <cmath>
#include <stdexcept>

namespace muitare::sim::hil {

SimulatedHardware::SimulatedHardware(Simulation& sim, DriveBus& drives, LidarOutput& lidar)
    : sim_(sim), drives_(drives), lidar_(lidar) {
  if (drives.size() != sim.robot_count()) throw std::invalid_argument("SimulatedHardware: one drive per robot");
  for (int i = 0; i < sim.robot_count(); ++i) last_position_W_.push_back(sim.T_W_base(i).translation());
}

void SimulatedHardware::step(uint64_t t_unix_us) {
  const TimeUs now = sim_.sim_time_us();
  const double dt = sim_.config().physics_dt_s;
  for (int i = 0; i < sim_.robot_count(); ++i) {
    const Eigen::Isometry3d odom = sim_.odometry_T_Ai_base(i);
    const Eigen::Vector3d p_W = sim_.T_W_base(i).translation();
    OdometrySample o;
    o.x = odom.translation().x();
    o.y = odom.translation().y();
    o.yaw = std::atan2(odom.linear()(1, 0), odom.linear()(0, 0));
    o.true_speed_mps = (p_W - last_position_W_[static_cast<size_t>(i)]).norm() / dt;  // over the last step
    last_position_W_[static_cast<size_t>(i)] = p_W;
    DriveNode& drive = drives_.drive(i);
    drive.step(now, o);
    const WheelTarget t = drive.target();
    sim_.set_velocity_command(i, t.forward_mps, t.yaw_rate_rps);
  }
  sim_.step();
  for (int i = 0; i < sim_.robot_count(); ++i)
    for (const LidarChunk& c : sim_.take_lidar(i)) lidar_.emit(i, c, t_unix_us);
}

}  // namespace muitare::sim::hil
