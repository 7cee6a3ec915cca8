#include "sim/hil/simulated_hardware.hpp"

#include <cmath>
#include <stdexcept>

namespace muitare::sim::hil {

namespace {

// One IMU noise stream per robot, independent of the simulator's own streams (splitmix64).
uint64_t imu_seed(uint64_t seed, int robot) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (0x1A0ULL * 1024 + static_cast<uint64_t>(robot) + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}  // namespace

SimulatedHardware::SimulatedHardware(Simulation& sim, DriveBus& drives, LidarOutput& lidar, bool imu_enabled,
                                     const ImuConfig& imu)
    : sim_(sim), drives_(drives), lidar_(lidar), imu_enabled_(imu_enabled) {
  if (drives.size() != sim.robot_count()) throw std::invalid_argument("SimulatedHardware: one drive per robot");
  for (int i = 0; i < sim.robot_count(); ++i) {
    last_position_W_.push_back(sim.T_W_base(i).translation());
    last_T_W_B_.push_back(sim.T_W_base(i));
    imus_.emplace_back(imu, imu_seed(sim.config().seed, i));
  }
}

void SimulatedHardware::step(uint64_t t_unix_us) {
  const TimeUs now = sim_.sim_time_us();
  const double dt = sim_.config().physics_dt_s;
  for (int i = 0; i < sim_.robot_count(); ++i) {
    const size_t k = static_cast<size_t>(i);
    // The drifting odometry in a gravity-aligned frame at the start: A_i is the start pose of the base
    // (tilted where the robot started on a slope), so turn it by the start's rotation.
    Eigen::Isometry3d odom = sim_.odometry_T_Ai_base(i);
    odom.linear() = sim_.T_W_Ai(i).linear() * odom.linear();
    odom.translation() = sim_.T_W_Ai(i).linear() * odom.translation();
    const Eigen::Isometry3d T_W_B = sim_.T_W_base(i);
    OdometrySample o;
    double roll = 0;
    roll_pitch_yaw(odom.linear(), roll, o.pitch, o.yaw);
    o.x = odom.translation().x();
    o.y = odom.translation().y();
    o.z = odom.translation().z();
    if (!imu_enabled_) o.z = o.pitch = 0;  // the planar robot: no attitude to lay the wheels on
    o.true_speed_mps = (T_W_B.translation() - last_position_W_[k]).norm() / dt;  // over the last step
    last_position_W_[k] = T_W_B.translation();
    const ImuSample imu = imus_[k].measure(last_T_W_B_[k], T_W_B, dt);
    last_T_W_B_[k] = T_W_B;
    DriveNode& drive = drives_.drive(i);
    drive.step(now, o, imu_enabled_ ? &imu : nullptr);
    const WheelTarget t = drive.target();
    sim_.set_velocity_command(i, t.forward_mps, t.yaw_rate_rps);
  }
  sim_.step();
  for (int i = 0; i < sim_.robot_count(); ++i)
    for (const LidarChunk& c : sim_.take_lidar(i)) lidar_.emit(i, c, t_unix_us);
}

}  // namespace muitare::sim::hil
