#include "sim/hil/hil_run.hpp"

#include <poll.h>
#include <time.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include "shared/bus/open_port.hpp"
#include "sim/hil/ground_truth_log.hpp"
#include "sim/hil/realtime_pacer.hpp"
#include "sim/hil/simulated_hardware.hpp"
#include "sim/picture/top_view.hpp"
#include "sim/simulation.hpp"

namespace muitare::sim::hil {

namespace {

constexpr TimeUs kTrajectoryPeriodUs = 200'000;  // 5 Hz true poses
constexpr TimeUs kTimelinePeriodUs = 1'000'000;  // 1 Hz explored volume (and the progress line)

double yaw_of(const Eigen::Isometry3d& T) { return std::atan2(T.linear()(1, 0), T.linear()(0, 0)); }

PoseSample pose_sample(const Eigen::Isometry3d& T, double t_unix_s) {
  PoseSample p;
  p.t_unix_s = t_unix_s;
  p.x = T.translation().x();
  p.y = T.translation().y();
  p.z = T.translation().z();
  p.yaw = yaw_of(T);
  return p;
}

}  // namespace

double unix_now_s() {
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

struct HilRun::Impl {
  HilConfig config;
  std::unique_ptr<LidarOutput> lidar;
  std::unique_ptr<Simulation> sim;
  std::unique_ptr<bus::PollablePort> port;
  std::unique_ptr<DriveBus> drives;
  std::unique_ptr<GroundTruthLog> truth;

  // Routes bus frames as they come until the next step is due.
  void read_bus_until(TimeUs due_mono_us, TimeUs sim_now_us) {
    for (;;) {
      const size_t n = drives->poll(sim_now_us, config.max_frames_per_read);
      const TimeUs now = bus::monotonic_now_us();
      if (now >= due_mono_us) return;
      // A full read may leave frames in the port's read-ahead, which poll() on the descriptor does not see.
      if (n == config.max_frames_per_read) continue;
      const TimeUs wait = due_mono_us - now;
      const timespec ts{static_cast<time_t>(wait / 1000000u), static_cast<long>((wait % 1000000u) * 1000u)};
      pollfd p{port->poll_fd(), POLLIN, 0};
      const int r = ::ppoll(&p, 1, &ts, nullptr);
      if (r < 0 && errno == EINTR) return;  // a signal: let the loop look at the stop flag
      if (r < 0 || (r > 0 && n == 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL)) != 0)) {
        // The descriptor failed (the bus went away; the port counts it and may rejoin): keep time
        // without spinning on it.
        ::nanosleep(&ts, nullptr);
        return;
      }
    }
  }

  void sample_truth(double t_unix) {
    for (int i = 0; i < sim->robot_count(); ++i) truth->add_pose(i, pose_sample(sim->T_W_base(i), t_unix));
  }

  bool write_outputs(HilSummary& s) {
    bool ok = true;
    truth->set_realtime_factor(s.realtime_factor);
    if (!config.ground_truth_path.empty()) {
      std::string error;
      if (!truth->write_file(config.ground_truth_path, &error)) {
        std::fprintf(stderr, "muitare-sim hil: %s\n", error.c_str());
        ok = false;
      }
    }
    if (!config.picture_path.empty()) {
      try {
        TopViewImage image(sim->world(), sim->ray_caster());
        image.draw_free_space(sim->free_space());
        for (int i = 0; i < sim->robot_count(); ++i) {
          std::vector<Eigen::Vector2d> xy;
          for (const Eigen::Vector3d& p : sim->trajectory(i)) xy.push_back(p.head<2>());
          image.draw_path(xy, robot_colour(i), 2);
          if (!xy.empty()) {
            image.draw_marker(xy.front(), robot_colour(i), MarkerShape::kSquare, 7);
            image.draw_marker(xy.back(), robot_colour(i), MarkerShape::kCircle, 7);
          }
        }
        image.write_png(config.picture_path);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "muitare-sim hil: %s\n", e.what());
        ok = false;
      }
    }
    return ok;
  }
};

HilRun::HilRun(const HilConfig& config, std::unique_ptr<LidarOutput> lidar) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.config = config;
  m.lidar = lidar ? std::move(lidar) : std::make_unique<NullLidarOutput>();
  bus::ErrorText err;  // the bus first: a bus that is not there fails before the world is built
  m.port = bus::open_os_port(config.bus, bus::PortOptions{}, &err);
  if (!m.port) throw std::runtime_error("cannot open bus " + config.bus + ": " + err.c_str());
  m.sim = std::make_unique<Simulation>(config.scenario);
  DriveNodeConfig drive = config.drive;
  drive.max_forward_mps = static_cast<float>(config.scenario.vehicle.max_speed_mps);
  drive.max_yaw_rate_rps = static_cast<float>(config.scenario.vehicle.max_yaw_rate_rps);
  m.drives = std::make_unique<DriveBus>(*m.port, m.sim->robot_count(), drive);
  m.truth = std::make_unique<GroundTruthLog>(m.sim->world().name, config.scenario.seed, m.sim->explorable_volume_m3(),
                                             m.sim->robot_count());
  for (int i = 0; i < m.sim->robot_count(); ++i) {
    m.truth->set_start(i, pose_sample(m.sim->T_W_Ai(i), 0));
  }
}

HilRun::~HilRun() = default;

HilSummary HilRun::run(const volatile std::sig_atomic_t* stop) {
  Impl& m = *impl_;
  Simulation& sim = *m.sim;
  const int robots = sim.robot_count();
  const TimeUs step_us = static_cast<TimeUs>(std::llround(sim.config().physics_dt_s * 1e6));
  const TimeUs duration_us = static_cast<TimeUs>(std::llround(m.config.duration_s * 1e6));
  const TimeUs start_mono = bus::monotonic_now_us();
  RealtimePacer pacer(step_us, start_mono);
  SimulatedHardware hardware(sim, *m.drives, *m.lidar, m.config.imu_enabled, m.config.imu);
  HilSummary s;
  TimeUs next_trajectory_us = 0, next_timeline_us = 0;

  while (*stop == 0 && (duration_us == 0 || sim.sim_time_us() < duration_us)) {
    m.drives->poll(sim.sim_time_us(), m.config.max_frames_per_read);
    const double t_unix = unix_now_s();
    hardware.step(static_cast<uint64_t>(t_unix * 1e6));
    const TimeUs sim_now = sim.sim_time_us();
    if (sim_now >= next_trajectory_us) {
      m.sample_truth(t_unix);
      next_trajectory_us += kTrajectoryPeriodUs;
    }
    if (sim_now >= next_timeline_us) {
      const double explored = sim.explored_explorable_volume_m3();
      m.truth->add_volume(VolumeSample{t_unix, explored});
      next_timeline_us += kTimelinePeriodUs;
      if (m.config.progress) {
        const double explorable = sim.explorable_volume_m3();
        std::fprintf(stderr, "\rhil %7.1f s  explored %8.1f / %.1f m3 (%4.1f %%)  %.2fx real time ", sim.sim_time(), explored,
                     explorable, explorable > 0 ? 100.0 * explored / explorable : 0.0,
                     pacer.total_factor(bus::monotonic_now_us()));
        std::fflush(stderr);
      }
    }

    const TimeUs due = pacer.after_step(bus::monotonic_now_us());
    if (std::optional<double> f = pacer.take_window_factor(); f && *f < m.config.slow_warning_factor) {
      ++s.slow_windows;
      std::fprintf(stderr, "%smuitare-sim hil: cannot keep real time: %.2fx over the last 5 s (%d robots, %d lidar columns)\n",
                   m.config.progress ? "\n" : "", *f, robots,
                   static_cast<int>(std::lround(360.0 / sim.config().lidar.horizontal_resolution_deg)));
    }
    m.read_bus_until(due, sim_now);
  }
  // Leave every vehicle stopped (the drives stop by themselves on timeout; this is for the summary).
  for (int i = 0; i < robots; ++i) sim.set_velocity_command(i, 0, 0);

  const TimeUs end_mono = bus::monotonic_now_us();
  s.sim_s = sim.sim_time();
  s.wall_s = static_cast<double>(end_mono - start_mono) * 1e-6;
  s.realtime_factor = pacer.total_factor(end_mono);
  s.lag_resets = pacer.lag_resets();
  s.explored_m3 = sim.explored_explorable_volume_m3();
  s.explorable_m3 = sim.explorable_volume_m3();
  s.bus = m.drives->counters();
  s.drives = m.drives->drive_totals();
  for (int i = 0; i < robots; ++i) {
    const LidarOutputCounters c = m.lidar->counters(i);
    s.lidar.packets_sent += c.packets_sent;
    s.lidar.send_errors += c.send_errors;
  }
  m.sample_truth(unix_now_s());
  m.truth->add_volume(VolumeSample{unix_now_s(), s.explored_m3});
  if (m.config.progress) std::fprintf(stderr, "\n");
  s.files_written = m.write_outputs(s);
  return s;
}

}  // namespace muitare::sim::hil
