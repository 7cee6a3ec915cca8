#include "sim/simulation.hpp"

#include "sim/lidar/ray_caster.hpp"
#include "sim/lidar/spinning_lidar.hpp"
#include "sim/lidar/two_lane_runner.hpp"
#include "sim/metrics/explored_volume.hpp"
#include "sim/odometry/drift_model.hpp"
#include "sim/physics/physics_world.hpp"
#include "sim/world/free_space.hpp"
#include "sim/world/start_poses.hpp"
#include "sim/world/world_factory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace muitare::sim {
namespace {

// Independent seeded streams per purpose and robot (splitmix64 of the scenario seed).
uint64_t derive_seed(uint64_t seed, uint64_t stream, uint64_t robot) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream * 1024 + robot + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

constexpr double kSensorHeightAboveBase = 0.45;
constexpr double kExplorableHeight = 3.0;  // free space above walkable ground that counts as explorable

// Ray against an oriented box (slab test in the box frame); returns distance or +inf.
double ray_box(const Eigen::Isometry3d& T_box_W, const Eigen::Vector3d& half, const Eigen::Vector3d& o_W,
               const Eigen::Vector3d& d_W, double t_max) {
  const Eigen::Vector3d o = T_box_W * o_W, d = T_box_W.linear() * d_W;
  double t0 = 0, t1 = t_max;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (std::abs(o[k]) > half[k]) return std::numeric_limits<double>::infinity();
      continue;
    }
    double a = (-half[k] - o[k]) / d[k], b = (half[k] - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return std::numeric_limits<double>::infinity();
  }
  return t0;
}

}  // namespace

struct RobotRuntime {
  Eigen::Isometry3d T_W_A;
  Eigen::Isometry3d T_W_base_prev;
  DriftModel drift;
  std::mt19937_64 noise_rng;
  std::normal_distribution<double> normal{0.0, 1.0};
  uint64_t columns_done = 0;
  std::vector<LidarChunk> pending;
  RobotMetrics metrics;
  bool was_touching = false;
  bool was_touching_robot = false;
  std::vector<Eigen::Vector3d> trajectory;
  // Per step scratch for the lidar passes.
  Eigen::Isometry3d T_W_sensor = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Isometry3d> T_box_W_others;
  std::vector<Eigen::Vector2d> centres_W_others;  // box centres (x, y) for the per-column pre-check
};

struct ColumnJob {
  int robot;
  uint64_t column;  // columns swept since the start (revolution = column / columns)
};

struct Simulation::Impl {
  World world;
  std::unique_ptr<RayCaster> caster;
  std::unique_ptr<FreeSpaceGraph> free_space;
  std::unique_ptr<PhysicsWorld> physics;
  std::unique_ptr<SpinningLidar> lidar;
  std::unique_ptr<ExploredVolume> explored;
  std::vector<RobotRuntime> robots;
  Eigen::Isometry3d T_base_sensor = Eigen::Isometry3d::Identity();
  Eigen::Vector3d robot_box_centre, robot_box_half;  // in the base frame, for rays hitting other robots
  uint64_t t_us = 0, dt_us = 0;
  uint64_t steps = 0;
  std::unique_ptr<TwoLaneRunner> runner;
  std::vector<ColumnJob> jobs;
  std::vector<float> distances;
};

Simulation::Simulation(const ScenarioConfig& config) : config_(config), impl_(std::make_unique<Impl>()) {
  validate(config);
  Impl& s = *impl_;
  s.world = make_world(config.world, config.seed, config.size_scale);
  const double* region = config.mesh_start_region;
  if (config.world.rfind("mesh:", 0) == 0 && region[2] > region[0] && region[3] > region[1])
    s.world.start_region = Eigen::Vector4d(region[0], region[1], region[2], region[3]);
  s.caster = std::make_unique<RayCaster>(s.world.mesh);
  s.free_space = std::make_unique<FreeSpaceGraph>(s.world, *s.caster);
  const std::vector<StartPose> starts =
      choose_start_poses(s.world, *s.free_space, *s.caster, config, derive_seed(config.seed, 1, 0));  // the run's caster, not a second BVH
  s.physics = std::make_unique<PhysicsWorld>(s.world.mesh, config.vehicle, config.physics_dt_s);
  s.lidar = std::make_unique<SpinningLidar>(config.lidar);
  s.runner = std::make_unique<TwoLaneRunner>(config.parallel_lidar);
  s.explored = std::make_unique<ExploredVolume>(s.world.bounds, config.coverage.voxel_m, config.coverage.coverage_range_m);
  s.dt_us = static_cast<uint64_t>(std::llround(config.physics_dt_s * 1e6));
  s.T_base_sensor.translation() = Eigen::Vector3d(0, 0, kSensorHeightAboveBase);
  const VehicleShape& shape = s.physics->shape();
  const double z_lo = shape.skid_z_m - shape.skid_radius_m, z_hi = 0.05 + shape.body_height_m / 2;
  s.robot_box_centre = Eigen::Vector3d(0, 0, (z_lo + z_hi) / 2);
  s.robot_box_half = Eigen::Vector3d(shape.length_m / 2, shape.width_m / 2, (z_hi - z_lo) / 2);

  for (int i = 0; i < config.robots; ++i) {
    const int index = s.physics->add_robot(starts[i].ground, starts[i].yaw_rad);
    const Eigen::Isometry3d T_W_base = s.physics->state(index).T_W_base;
    RobotRuntime r{T_W_base, T_W_base, DriftModel(config.odometry, derive_seed(config.seed, 2, i)),
                   std::mt19937_64(derive_seed(config.seed, 3, i)), {}, 0, {}, {}, false, false, {}, {}, {}, {}};
    r.trajectory.push_back(T_W_base.translation());
    s.robots.push_back(std::move(r));
  }
  // Explorable reference: free space up to kExplorableHeight above the drivable ground of the component
  // the robots start in (what a ground robot's lidar can be expected to observe).
  const int comp = s.free_space->main_component();
  const double cell = s.free_space->config().cell_m;
  const double vox = config.coverage.voxel_m;
  for (const auto& c : s.free_space->cells()) {
    if (c.component != comp) continue;
    const Eigen::Vector3d p = s.free_space->cell_centre(c);
    const double top = std::min<double>(c.headroom, kExplorableHeight);
    for (double dz = std::min(vox, cell) * 0.5; dz < top; dz += std::min(vox, cell) * 0.5)
      s.explored->set_explorable(p + Eigen::Vector3d(0, 0, dz));
  }
}

Simulation::~Simulation() = default;

int Simulation::robot_count() const { return static_cast<int>(impl_->robots.size()); }

void Simulation::set_velocity_command(int robot, double forward_mps, double yaw_rate_rps) {
  if (!std::isfinite(forward_mps)) forward_mps = 0;
  if (!std::isfinite(yaw_rate_rps)) yaw_rate_rps = 0;
  impl_->physics->set_command(robot, forward_mps, yaw_rate_rps);
}

void Simulation::step() {
  Impl& s = *impl_;
  s.physics->step();
  s.t_us += s.dt_us;
  ++s.steps;
  const double dt = config_.physics_dt_s;
  const int n = robot_count();
  for (int i = 0; i < n; ++i) {
    RobotRuntime& r = s.robots[i];
    const VehicleState& st = s.physics->state(i);
    const Eigen::Isometry3d T_prev_now = r.T_W_base_prev.inverse() * st.T_W_base;
    r.metrics.distance_m += T_prev_now.translation().norm();
    r.drift.integrate(T_prev_now);
    r.T_W_base_prev = st.T_W_base;
    if (st.touching_obstacle && !r.was_touching) ++r.metrics.collisions;
    r.was_touching = st.touching_obstacle;
    if (st.touching_robot && !r.was_touching_robot) ++r.metrics.robot_contacts;
    if (st.touching_robot) r.metrics.robot_contact_s += dt;
    r.was_touching_robot = st.touching_robot;
    const double speed = st.linear_velocity_W.norm();
    if (std::abs(st.commanded_forward_mps) > 0.1 && speed < 0.05) r.metrics.stuck_time_s += dt;
    if (s.t_us % 100000 < s.dt_us) r.trajectory.push_back(st.T_W_base.translation());
  }

  // Lidar: the columns each sensor swept during this step, cast at the pose at the end of the step.
  // Pass 1 plans the columns, pass 2 casts them on two lanes (pure), pass 3 adds noise, builds the
  // chunks and marks coverage in a fixed order (so the split never changes a result).
  const uint64_t target = s.lidar->columns_swept_until(s.t_us);
  const int channels = s.lidar->channels();
  const LidarConfig& lc = config_.lidar;
  s.jobs.clear();
  for (int i = 0; i < n; ++i) {
    RobotRuntime& r = s.robots[i];
    r.T_W_sensor = s.physics->state(i).T_W_base * s.T_base_sensor;
    r.T_box_W_others.clear();
    r.centres_W_others.clear();
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      const Eigen::Isometry3d& T = s.physics->state(j).T_W_base;
      if ((T.translation() - r.T_W_sensor.translation()).norm() < lc.max_range_m + 1.0) {
        Eigen::Isometry3d T_W_box = T;
        T_W_box.translation() += T.linear() * s.robot_box_centre;
        r.T_box_W_others.push_back(T_W_box.inverse());
        r.centres_W_others.push_back(T_W_box.translation().head<2>());
      }
    }
    for (uint64_t k = r.columns_done; k < target; ++k) s.jobs.push_back({i, k});
  }
  s.distances.resize(s.jobs.size() * channels);
  const size_t half = s.jobs.size() / 2;
  s.runner->run([&](int lane) {
    std::vector<Eigen::Vector3f> dirs_W(channels);
    const size_t from = lane == 0 ? 0 : half, to = lane == 0 ? half : s.jobs.size();
    for (size_t jb = from; jb < to; ++jb) {
      const ColumnJob& job = s.jobs[jb];
      const RobotRuntime& r = s.robots[job.robot];
      const Eigen::Matrix3f R = r.T_W_sensor.linear().cast<float>();
      const Eigen::Vector3f o = r.T_W_sensor.translation().cast<float>();
      const Eigen::Vector3f* dirs_s = s.lidar->column_directions(static_cast<int>(job.column % s.lidar->columns()));
      for (int c = 0; c < channels; ++c) dirs_W[c] = R * dirs_s[c];
      float* dist = &s.distances[jb * channels];
      s.caster->cast_distances(o, dirs_W.data(), channels, 0.0f, static_cast<float>(lc.max_range_m), dist);
      // Other robots: only those whose bounding circle the column's vertical plane passes through.
      const Eigen::Vector2d col_xy = dirs_W[0].head<2>().cast<double>().normalized();
      for (size_t b = 0; b < r.T_box_W_others.size(); ++b) {
        const Eigen::Vector2d v = r.centres_W_others[b] - o.head<2>().cast<double>();
        if (v.dot(col_xy) < -1.0 || std::abs(v.x() * col_xy.y() - v.y() * col_xy.x()) > 0.8) continue;
        for (int c = 0; c < channels; ++c) {
          const double d = dist[c] < 0 ? lc.max_range_m : dist[c];
          const double t = ray_box(r.T_box_W_others[b], s.robot_box_half, o.cast<double>(), dirs_W[c].cast<double>(), d);
          if (t < d || (dist[c] < 0 && t <= d)) dist[c] = static_cast<float>(t);
        }
      }
      // Coverage from the noise-free ranges (a set union: the same whichever lane marks first).
      if (static_cast<int>(job.column % s.lidar->columns()) % config_.coverage.column_stride == 0)
        for (int c = 0; c < channels; ++c)
          s.explored->observe_ray(o.cast<double>(), dirs_W[c].cast<double>(), dist[c] >= 0 ? dist[c] : lc.max_range_m,
                                  dist[c] >= 0);
    }
  });
  const int columns = s.lidar->columns();
  size_t jb = 0;
  for (int i = 0; i < n; ++i) {
    RobotRuntime& r = s.robots[i];
    const Pose3f odom = to_pose3f(r.drift.T_A_base());
    while (r.columns_done < target) {
      const uint64_t scan = r.columns_done / columns;
      const uint64_t end = std::min<uint64_t>(target, (scan + 1) * columns);
      LidarChunk chunk;
      chunk.stamp_us = s.t_us;
      chunk.T_Ai_base = odom;
      chunk.scan_index = static_cast<uint32_t>(scan);
      chunk.first_column = static_cast<uint16_t>(r.columns_done % columns);
      chunk.end_column = static_cast<uint16_t>(end - scan * columns);
      chunk.ends_scan = end == (scan + 1) * columns;
      chunk.points.reserve((end - r.columns_done) * channels);
      for (uint64_t k = r.columns_done; k < end; ++k, ++jb) {
        const int col = static_cast<int>(k % columns);
        const Eigen::Vector3f* dirs_s = s.lidar->column_directions(col);
        const float* dist = &s.distances[jb * channels];
        for (int c = 0; c < channels; ++c) {
          if (dist[c] < 0) continue;
          const double noisy = dist[c] + lc.range_noise_stddev_m * r.normal(r.noise_rng);
          if (noisy < lc.min_range_m || noisy > lc.max_range_m) continue;
          const Eigen::Vector3f p = dirs_s[c] * static_cast<float>(noisy);
          chunk.points.push_back({p.x(), p.y(), p.z(), static_cast<uint8_t>(c), 0, s.lidar->azimuth_cdeg(col)});
        }
      }
      r.columns_done = end;
      r.pending.push_back(std::move(chunk));
    }
  }
}

double Simulation::sim_time() const { return static_cast<double>(impl_->t_us) * 1e-6; }
TimeUs Simulation::sim_time_us() const { return impl_->t_us; }

std::vector<LidarChunk> Simulation::take_lidar(int robot) {
  std::vector<LidarChunk> out;
  out.swap(impl_->robots.at(robot).pending);
  return out;
}

Pose3f Simulation::odometry(int robot) const { return to_pose3f(odometry_T_Ai_base(robot)); }
Eigen::Isometry3d Simulation::odometry_T_Ai_base(int robot) const { return impl_->robots.at(robot).drift.T_A_base(); }
Pose3f Simulation::T_base_sensor() const { return to_pose3f(impl_->T_base_sensor); }
Eigen::Isometry3d Simulation::T_base_sensor_iso() const { return impl_->T_base_sensor; }

const World& Simulation::world() const { return impl_->world; }
const FreeSpaceGraph& Simulation::free_space() const { return *impl_->free_space; }
const RayCaster& Simulation::ray_caster() const { return *impl_->caster; }
Eigen::Isometry3d Simulation::T_W_Ai(int robot) const { return impl_->robots.at(robot).T_W_A; }
Eigen::Isometry3d Simulation::T_W_base(int robot) const { return impl_->physics->state(robot).T_W_base; }
Eigen::Isometry3d Simulation::T_Ai_Aj(int i, int j) const { return T_W_Ai(i).inverse() * T_W_Ai(j); }
RobotMetrics Simulation::robot_metrics(int robot) const { return impl_->robots.at(robot).metrics; }
const std::vector<Eigen::Vector3d>& Simulation::trajectory(int robot) const { return impl_->robots.at(robot).trajectory; }
const ExploredVolume& Simulation::explored() const { return *impl_->explored; }
double Simulation::explored_volume_m3() const { return impl_->explored->explored_m3(); }
double Simulation::explorable_volume_m3() const { return impl_->explored->explorable_m3(); }
double Simulation::explored_explorable_volume_m3() const {
  return impl_->explored->explored_explorable_voxels() * impl_->explored->voxel_volume_m3();
}

Pose3f to_pose3f(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.rotation());
  Pose3f p;
  p.t = {static_cast<float>(T.translation().x()), static_cast<float>(T.translation().y()),
         static_cast<float>(T.translation().z())};
  p.q = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
  return p;
}

Eigen::Isometry3d to_isometry(const Pose3f& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(p.t.x, p.t.y, p.t.z);
  T.linear() = Eigen::Quaterniond(p.q.w, p.q.x, p.q.y, p.q.z).normalized().toRotationMatrix();
  return T;
}

}  // namespace muitare::sim
