// bench-hil: what one hil step costs, so the headroom over real time is known before a run: the
// simulator, the drive nodes on a MemBus (commanded at 50 Hz by a stand-in agent) and the VLP-16 packets
// sent over UDP, stepped as fast as they go (no pacing). x_realtime = simulated / wall seconds; the hil
// loop needs at least 1 (plus the bus reading and the other processes on the same machine).
//   BENCH hil.<world>.<robots>r.<columns>c.x_realtime <value> x
//   BENCH hil.<world>.<robots>r.<columns>c.step_us_p99 <value> us
// MUITARE_BENCH_ONLY: a name prefix (e.g. "hil.rooms").
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "shared/bus/mem/mem_bus.hpp"
#include "shared/protocol/messages.hpp"
#include "sim/hil/lidar_output_factory.hpp"
#include "sim/hil/simulated_hardware.hpp"

using namespace muitare;
using namespace muitare::sim;

namespace {

bool wanted(const std::string& name) {
  const char* only = std::getenv("MUITARE_BENCH_ONLY");
  if (only == nullptr || only[0] == '\0') return true;
  const std::string p = only;
  return name.compare(0, p.size(), p) == 0 || p.compare(0, name.size(), name) == 0;
}

void run_case(const std::string& world, double scale, int robots, int columns, double seconds) {
  const std::string name = "hil." + world + "." + std::to_string(robots) + "r." + std::to_string(columns) + "c";
  if (!wanted(name)) return;
  ScenarioConfig cfg;
  cfg.world = world;
  cfg.size_scale = scale;
  cfg.robots = robots;
  cfg.seed = 4;
  cfg.lidar.horizontal_resolution_deg = 360.0 / columns;
  Simulation sim(cfg);
  bus::MemBus bus;
  auto agent = bus.attach();
  auto drive_port = bus.attach();
  hil::DriveBus drives(*drive_port, robots, hil::DriveNodeConfig{});
  std::string error;
  // High ports nobody listens on: the packets are built and sent (the cost), then dropped by the kernel.
  auto lidar = hil::make_lidar_output(47000, robots, columns, cfg.lidar.rotation_hz, &error);
  if (!lidar) {
    std::fprintf(stderr, "bench-hil: %s\n", error.c_str());
    return;
  }
  hil::SimulatedHardware hw(sim, drives, *lidar);
  std::vector<double> step_us;
  const auto t0 = std::chrono::steady_clock::now();
  const long steps = std::lround(seconds / cfg.physics_dt_s);
  for (long k = 0; k < steps; ++k) {
    const TimeUs now = sim.sim_time_us();
    if (now % 20'000 == 0)
      for (int r = 1; r <= robots; ++r) {
        protocol::VelocityCommand m;
        m.forward_mps = 1.0f;
        m.yaw_rate_rps = 0.3f * std::sin(0.5 * now * 1e-6 + r);
        m.timeout_ms = 100;
        agent->send(protocol::encode(m, static_cast<protocol::NodeId>(r), protocol::drive_node_of(static_cast<protocol::NodeId>(r))), 0);
      }
    const auto s0 = std::chrono::steady_clock::now();
    bus.advance_to(now);
    drives.poll(now, 512);
    hw.step(static_cast<uint64_t>(now));
    step_us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - s0).count());
    can::Frame f;
    while (agent->receive(f, nullptr) == can::ReceiveResult::kFrame) {
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::sort(step_us.begin(), step_us.end());
  std::printf("BENCH %s.x_realtime %.1f x\n", name.c_str(), sim.sim_time() / wall);
  std::printf("BENCH %s.step_us_p99 %.0f us\n", name.c_str(), step_us[step_us.size() * 99 / 100]);
  std::fflush(stdout);
}

}  // namespace

int main() {
  run_case("rooms", 1.0, 2, 900, 20);
  run_case("rooms", 1.0, 3, 1800, 20);
  run_case("garage", 1.0, 3, 900, 20);
  run_case("campus", 1.0, 3, 900, 20);
  return 0;
}
