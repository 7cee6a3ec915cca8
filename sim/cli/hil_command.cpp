// muitare-sim hil WORLD --bus BUS --agents N: the world in real time as the robots' hardware (drive
// controller CAN nodes and VLP-16 lidars over UDP) for separate agent and server processes. Stops on
// SIGINT/SIGTERM or --duration-s, then writes the ground truth and trajectories.png.
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <filesystem>

#include "sim/cli/commands.hpp"
#include "sim/cli/flags.hpp"
#include "sim/hil/hil_run.hpp"
#include "sim/hil/lidar_output_factory.hpp"

namespace muitare::sim::cli {

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_stop_signal(int) { g_stop = 1; }

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: the loop's wait returns at once with EINTR
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

}  // namespace

int hil_command(int argc, char** argv) {
  const Flags flags(argc, argv,
                    {"bus", "agents", "seed", "lidar-port-base", "duration-s", "ground-truth", "picture", "scale",
                     "lidar-columns", "progress", "placement"});
  if (flags.positionals().size() != 1) throw UsageError("expects exactly one world NAME");
  if (!flags.has("bus")) throw UsageError("--bus socketcan:IF|bus:NAME is required");
  hil::HilConfig cfg;
  cfg.bus = flags.text("bus", "");
  if (cfg.bus.rfind("mem:", 0) == 0) throw UsageError("--bus: mem: is in-process only; use socketcan:IF or bus:NAME");
  cfg.scenario.world = flags.positionals()[0];
  cfg.scenario.robots = static_cast<int>(flags.integer("agents", 2, 1, 32));
  cfg.scenario.seed = flags.seed("seed", 1);
  cfg.scenario.size_scale = flags.number("scale", 1.0, 0.05, 4.0);
  cfg.scenario.start_placement = parse_start_placement(flags.text("placement", "random"), "--placement");
  const int columns = static_cast<int>(flags.integer("lidar-columns", 900, 90, 7200));
  if (36000 % columns != 0)
    throw UsageError("flag --lidar-columns: " + std::to_string(columns) + " must divide 36000 (whole centidegrees)");
  // A VLP-16: 16 lasers from -15 to +15 degrees (2 degrees apart, ring r at -15 + 2 r), 10 Hz, 100 m.
  cfg.scenario.lidar.channels = 16;
  cfg.scenario.lidar.min_elevation_deg = -15.0;
  cfg.scenario.lidar.max_elevation_deg = 15.0;
  cfg.scenario.lidar.rotation_hz = 10.0;
  cfg.scenario.lidar.max_range_m = 100.0;
  cfg.scenario.lidar.horizontal_resolution_deg = 360.0 / columns;
  const int port_base = static_cast<int>(flags.integer("lidar-port-base", 2368, 0, 65535));
  if (port_base != 0 && port_base + cfg.scenario.robots - 1 > 65535)
    throw UsageError("flag --lidar-port-base: the last robot's port would exceed 65535");
  cfg.duration_s = flags.number("duration-s", 0.0, 0.0, 86400.0 * 365);
  cfg.ground_truth_path = flags.text("ground-truth", "");
  if (flags.has("picture")) {
    cfg.picture_path = flags.text("picture", "");
  } else if (!cfg.ground_truth_path.empty()) {
    const std::filesystem::path dir = std::filesystem::path(cfg.ground_truth_path).parent_path();
    cfg.picture_path = (dir.empty() ? std::filesystem::path("trajectories.png") : dir / "trajectories.png").string();
  }
  const std::string progress = flags.text("progress", "auto");
  if (progress != "auto" && progress != "off") throw UsageError("flag --progress: '" + progress + "' (auto, off)");
  cfg.progress = progress == "auto" && ::isatty(2) == 1;
  validate(cfg.scenario);
  for (const std::string& file : {cfg.ground_truth_path, cfg.picture_path}) {
    const std::filesystem::path dir = std::filesystem::path(file).parent_path();
    std::error_code ec;
    if (!file.empty() && !dir.empty() && !std::filesystem::create_directories(dir, ec) && ec)
      throw UsageError("cannot create the folder of " + file + ": " + ec.message());
  }

  install_stop_handlers();
  std::string lidar_error;
  std::unique_ptr<hil::LidarOutput> lidar =
      hil::make_lidar_output(port_base, cfg.scenario.robots, columns, cfg.scenario.lidar.rotation_hz, &lidar_error);
  if (!lidar) {
    std::fprintf(stderr, "muitare-sim hil: lidar: %s\n", lidar_error.c_str());
    return 1;
  }
  hil::HilRun run(cfg, std::move(lidar));
  std::fprintf(stderr, "muitare-sim hil: world %s, %d robots (drive nodes 0x%02x..0x%02x) on %s, lidar %s\n",
               cfg.scenario.world.c_str(), cfg.scenario.robots, protocol::drive_node_of(1),
               protocol::drive_node_of(static_cast<protocol::NodeId>(cfg.scenario.robots)), cfg.bus.c_str(),
               port_base == 0 ? "off" : ("vlp16 udp 127.0.0.1:" + std::to_string(port_base) + "..").c_str());
  const hil::HilSummary s = run.run(&g_stop);
  std::printf("hil sim_s %.2f wall_s %.2f realtime_factor %.3f lag_resets %llu slow_windows %d explored_m3 %.1f "
              "explorable_m3 %.1f\n",
              s.sim_s, s.wall_s, s.realtime_factor, static_cast<unsigned long long>(s.lag_resets), s.slow_windows,
              s.explored_m3, s.explorable_m3);
  std::printf("bus frames_rx %llu for_drives %llu other_traffic %llu not_protocol %llu rx_errors %llu budget_exhausted %llu\n",
              static_cast<unsigned long long>(s.bus.frames_rx), static_cast<unsigned long long>(s.bus.for_drives),
              static_cast<unsigned long long>(s.bus.other_traffic), static_cast<unsigned long long>(s.bus.not_protocol),
              static_cast<unsigned long long>(s.bus.rx_errors), static_cast<unsigned long long>(s.bus.budget_exhausted));
  std::printf("drives commands %llu malformed %llu clamped %llu rejected %llu unknown %llu timeouts %llu stalls %llu "
              "estops %llu odometry_sent %llu status_sent %llu tx_failures %llu\n",
              static_cast<unsigned long long>(s.drives.commands_applied),
              static_cast<unsigned long long>(s.drives.commands_malformed),
              static_cast<unsigned long long>(s.drives.commands_clamped),
              static_cast<unsigned long long>(s.drives.commands_rejected),
              static_cast<unsigned long long>(s.drives.frames_unknown), static_cast<unsigned long long>(s.drives.timeouts),
              static_cast<unsigned long long>(s.drives.stalls), static_cast<unsigned long long>(s.drives.emergency_stops),
              static_cast<unsigned long long>(s.drives.odometry_sent),
              static_cast<unsigned long long>(s.drives.status_sent),
              static_cast<unsigned long long>(s.drives.tx_failures));
  std::printf("lidar packets_sent %llu send_errors %llu\n", static_cast<unsigned long long>(s.lidar.packets_sent),
              static_cast<unsigned long long>(s.lidar.send_errors));
  if (!s.files_written) return 1;
  if (!cfg.ground_truth_path.empty()) std::printf("wrote %s\n", cfg.ground_truth_path.c_str());
  if (!cfg.picture_path.empty()) std::printf("wrote %s\n", cfg.picture_path.c_str());
  return 0;
}

}  // namespace muitare::sim::cli
