// muitare-server: the exploration server as a process on a CAN bus (hardware-in-loop runs, real robots).
//
//   muitare-server --bus socketcan:IF|bus:NAME [--strategy S] [--out DIR] [--name NAME] [--duration-s S]
//                  [--ground-truth FILE] [--progress auto|off] [--wait-bus-s S] [--can fd|classic] ...
//
// The same Server the simulation runs step in-process, here stepped in real time: it wakes for every
// frame (at the latest every millisecond). Agents may be up before it (they join on their next
// heartbeat), a restarted agent is a new session (new segment), a userspace bus that restarts or a
// SocketCAN interface that is re-created is rejoined (counted, logged). On SIGINT/SIGTERM or after --duration-s it writes the run report (the
// same files as a simulation run) and exits 0; 1 when the report could not be written, 2 on bad usage.
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <memory>
#include <thread>

#include "server/app/server.hpp"
#include "server/cli/agent_watch.hpp"
#include "server/cli/ground_truth.hpp"
#include "server/cli/loop_timing.hpp"
#include "server/cli/metered_port.hpp"
#include "server/cli/process_report.hpp"
#include "server/cli/server_options.hpp"
#include "shared/bus/open_port.hpp"
#include "shared/bus/socketcan/socketcan_port.hpp"
#include "shared/bus/userspace/userspace_port.hpp"

namespace {

using namespace muitare;
using namespace muitare::server;
using namespace muitare::server::cli;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double unix_now_s() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

std::string default_name(const ServerProcessOptions& o) {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof(buf), "%Y%m%d-%H%M%S", &tm);
  return std::string("hil-") + to_string(o.strategy) + "-" + buf;
}

void log_line(const std::string& s, bool progress_shown) {
  std::fprintf(stderr, "%smuitare-server: %s\n", progress_shown ? "\r\033[K" : "", s.c_str());
}

// The OS port for the address, retried for `wait_s` (the bus may come up after the server).
struct OpenedPort {
  std::unique_ptr<bus::PollablePort> port;
  bus::UserspaceBusPort* userspace = nullptr;  // set for bus:NAME (reconnect counters)
  bus::SocketCanPort* socketcan = nullptr;     // set for socketcan:IF (re-open counters)
  uint64_t losses() const { return userspace ? userspace->disconnects() : socketcan ? socketcan->losses() : 0; }
  uint64_t rejoins() const { return userspace ? userspace->reconnects() : socketcan ? socketcan->reopens() : 0; }
};
OpenedPort open_bus(const std::string& address, double wait_s) {
  bus::BusAddress parsed;
  bus::ErrorText err;
  OpenedPort out;
  if (bus::parse_bus_address(address, parsed, &err) != Status::kOk) {
    std::fprintf(stderr, "muitare-server: %s\n", err.c_str());
    return out;
  }
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  bool said = false;
  for (;;) {
    if (parsed.kind == bus::BusKind::kUserspace) {
      auto p = bus::UserspaceBusPort::open(parsed.name, bus::PortOptions{}, &err);
      out.userspace = p.get();
      out.port = std::move(p);
    } else if (parsed.kind == bus::BusKind::kSocketCan) {
      auto p = bus::SocketCanPort::open(parsed.name, bus::PortOptions{}, &err);
      out.socketcan = p.get();
      out.port = std::move(p);
    } else {
      out.port = bus::open_os_port(parsed, bus::PortOptions{}, &err);
    }
    if (out.port || g_stop != 0 || std::chrono::steady_clock::now() >= give_up) break;
    if (!said) std::fprintf(stderr, "muitare-server: waiting for %s (%s)\n", address.c_str(), err.c_str());
    said = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (!out.port) std::fprintf(stderr, "muitare-server: cannot open %s: %s\n", address.c_str(), err.c_str());
  return out;
}

// The ground truth, once the simulator has written it (it stops first): waits up to `wait_s` for a file
// newer than the server's start.
std::optional<GroundTruth> load_truth(const std::string& path, double wait_s, double unix_start_s,
                                      std::string& problem) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  for (;;) {
    struct stat st {};
    const bool fresh = ::stat(path.c_str(), &st) == 0 && static_cast<double>(st.st_mtime) + 1.0 >= unix_start_s;
    if (fresh || std::chrono::steady_clock::now() >= give_up) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  auto truth = read_ground_truth(path, &problem);
  if (!truth) std::fprintf(stderr, "muitare-server: %s (report without ground truth)\n", problem.c_str());
  return truth;
}

}  // namespace

int main(int argc, char** argv) {
  const ParseOutcome parsed = parse_server_options(argc, argv);
  if (!parsed.options) {
    if (!parsed.error.empty()) std::fprintf(stderr, "muitare-server: %s\n", parsed.error.c_str());
    std::fprintf(stderr, "%s", server_usage());
    return parsed.error.empty() ? 0 : 2;
  }
  const ServerProcessOptions& opt = *parsed.options;
  const std::string name = opt.name.empty() ? default_name(opt) : opt.name;
  const std::string dir = opt.out_dir + "/" + name;

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  OpenedPort bus_port = open_bus(opt.bus, opt.wait_bus_s);
  if (!bus_port.port) return g_stop != 0 ? 0 : 1;
  bus::BitRates rates{opt.nominal_bps, opt.classic_can ? opt.nominal_bps : opt.data_bps};
  MeteredPort metered(*bus_port.port, rates);

  ServerConfig sc;
  sc.strategy = opt.strategy;
  sc.link.isotp.tx_dl = opt.classic_can ? 8 : 64;
  sc.explore.seed = opt.seed;
  Server server(sc, metered);
  AgentWatch watch;
  LoopTiming loop_timing;

  const bool progress = opt.progress == ServerProcessOptions::Progress::kAuto && isatty(STDERR_FILENO);
  const TimeUs start_us = bus::monotonic_now_us();
  const double unix_start_s = unix_now_s();
  std::fprintf(stderr, "muitare-server: %s on %s, report to %s\n", to_string(opt.strategy), opt.bus.c_str(),
               dir.c_str());

  ProcessRunInfo info;
  info.strategy = to_string(opt.strategy);
  info.bus = opt.bus;
  info.seed = opt.seed;
  info.unix_start_s = unix_start_s;
  double next_watch_s = 0, next_sample_s = 0, next_progress_s = 0;
  uint64_t last_bus_ns = 0, disconnects = 0, reconnects = 0;
  size_t merges_logged = 0;
  std::string end_reason = "interrupted";
  double t = 0;
  for (;;) {
    if (g_stop != 0) break;
    t = static_cast<double>(bus::monotonic_now_us() - start_us) * 1e-6;
    if (opt.duration_s > 0 && t >= opt.duration_s) {
      end_reason = "duration";
      break;
    }
    const double cpu0_ms = thread_cpu_ms();
    server.step(static_cast<TimeUs>(t * 1e6));
    info.judge_inputs.sample_odometry(server.link().registry(), unix_start_s + t);  // to judge merges at their overlap
    const double step_wall_ms = static_cast<double>(bus::monotonic_now_us() - start_us) * 1e-3 - t * 1e3;
    const double step_cpu_ms = thread_cpu_ms() - cpu0_ms;
    loop_timing.record(t, step_wall_ms, step_cpu_ms);
    // A step this long means frames waited that long: say so, with whether the CPU was ours.
    if (step_wall_ms > 500)
      log_line("slow step at " + std::to_string(static_cast<int>(t)) + " s: " + std::to_string(static_cast<int>(step_wall_ms)) +
                   " ms wall, " + std::to_string(static_cast<int>(step_cpu_ms)) + " ms CPU",
               progress);
    if (t >= next_watch_s) {
      next_watch_s = t + 0.1;
      for (const auto& line : watch.update(server.link().registry(), t, unix_start_s + t)) log_line(line, progress);
      info.judge_inputs.stamp_keyframes(server.keyframes(), unix_start_s + t);
      for (; merges_logged < server.merges().size(); ++merges_logged) {
        const auto& m = server.merges()[merges_logged];
        log_line("merge: agent " + std::to_string(m.b.agent) + " into agent " + std::to_string(m.a.agent) +
                     "'s sub-map at " + std::to_string(static_cast<int>(m.time_s)) + " s",
                 progress);
      }
      if (bus_port.losses() != disconnects) {
        disconnects = bus_port.losses();
        log_line("bus " + opt.bus + " went away; rejoining (disconnect " + std::to_string(disconnects) + ")", progress);
      }
      if (bus_port.rejoins() != reconnects) {
        reconnects = bus_port.rejoins();
        log_line("bus " + opt.bus + " rejoined (reconnect " + std::to_string(reconnects) + ")", progress);
      }
    }
    if (t >= next_sample_s) {
      const double window = next_sample_s > 0 ? 1.0 : 1e-9;
      next_sample_s += 1.0;
      const uint64_t bus_ns = metered.traffic().bus_ns;
      ProcessSample s;
      s.t_s = t;
      s.t_unix_s = unix_start_s + t;
      s.merges = static_cast<int>(server.merges().size());
      s.submaps = server.submap_count();
      s.bus_load_pct = next_sample_s > 1.5 ? 100.0 * static_cast<double>(bus_ns - last_bus_ns) * 1e-9 / window : 0.0;
      s.keyframes = server.stats().keyframes;
      last_bus_ns = bus_ns;
      info.samples.push_back(s);
    }
    if (progress && t >= next_progress_s) {
      next_progress_s = t + 0.5;
      int online = 0;
      for (const auto& [id, r] : server.link().registry().agents()) online += r.online ? 1 : 0;
      std::fprintf(stderr, "\r\033[K  t=%5.0f s  agents %d  keyframes %llu  merges %zu  sub-maps %d  bus %.1f %%",
                   t, online, static_cast<unsigned long long>(server.stats().keyframes), server.merges().size(),
                   server.submap_count(), info.samples.empty() ? 0.0 : info.samples.back().bus_load_pct);
      std::fflush(stderr);
    }
    bus_port.port->wait_readable(1);
  }
  if (progress) std::fprintf(stderr, "\n");
  info.duration_s = t;
  const LoopTimingSummary lt = loop_timing.summary(t);
  info.server_loop = to_json(lt);
  std::fprintf(stderr,
               "muitare-server: loop: %llu steps, step p50 %.2f ms p99 %.1f ms max %.0f ms (CPU max %.0f ms, at %.0f s), "
               "%llu over 100 ms, busy %.0f %%, preempted %.1f s, longest gap %.0f ms\n",
               static_cast<unsigned long long>(lt.steps), lt.step_wall_ms_p50, lt.step_wall_ms_p99, lt.step_wall_ms_max,
               lt.step_cpu_ms_max, lt.slowest_step_at_s, static_cast<unsigned long long>(lt.steps_over_100ms),
               100 * lt.busy_share, lt.preempted_s, lt.gap_ms_max);
  info.end_reason = end_reason;
  info.bus_events = {{"disconnects", bus_port.losses()},
                     {"reconnects", bus_port.rejoins()},
                     {"port_errors", bus_port.port->counters().errors},
                     {"tx_overflows", bus_port.port->counters().tx_overflows}};

  std::string truth_problem = "not given";
  std::optional<GroundTruth> truth;
  if (!opt.ground_truth.empty()) truth = load_truth(opt.ground_truth, opt.ground_truth_wait_s, unix_start_s, truth_problem);
  const RunReport report = build_process_report(server, watch, metered.traffic(), info, truth ? &*truth : nullptr,
                                                truth_problem);
  const std::vector<std::string> problems = write_process_report(dir, report, server);
  for (const auto& p : problems) std::fprintf(stderr, "muitare-server: %s\n", p.c_str());
  std::fprintf(stderr, "muitare-server: stopped (%s) after %.1f s: %d agents, %llu keyframes, %zu merges; report in %s\n",
               end_reason.c_str(), t, report.agents, static_cast<unsigned long long>(server.stats().keyframes),
               report.merges.size(), dir.c_str());
  return problems.empty() ? 0 : 1;
}
