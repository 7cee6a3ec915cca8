// muitare-sim run SCENARIO [flags]: one simulation run end to end, report in OUT/<name>/.
// Fault flags --reboot ROBOT@SECONDS and --bus-off START_S:DURATION_S may be given several times.
// --candump FILE keeps the CAN traffic as a candump log (--candump report: <report folder>/can.log).
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "sim/cli/commands.hpp"
#include "sim/cli/flags.hpp"
#include "shared/protocol/ids.hpp"
#include "sim/runner/sim_run.hpp"

namespace muitare::sim::cli {
namespace {

RebootFault parse_reboot(const std::string& text) {
  const auto at = text.find('@');
  if (at == std::string::npos || at == 0 || at + 1 == text.size())
    throw UsageError("flag --reboot: '" + text + "' is not ROBOT@SECONDS (e.g. 2@60)");
  RebootFault f;
  try {
    size_t used = 0;
    f.robot = std::stoi(text.substr(0, at), &used) - 1;
    if (used != at) throw std::invalid_argument("robot");
    f.time_s = std::stod(text.substr(at + 1), &used);
    if (used != text.size() - at - 1) throw std::invalid_argument("time");
  } catch (const std::exception&) {
    throw UsageError("flag --reboot: '" + text + "' is not ROBOT@SECONDS (e.g. 2@60)");
  }
  if (f.robot < 0 || !(f.time_s >= 0)) throw UsageError("flag --reboot: robot is 1-based, time >= 0");
  return f;
}

BusOffFault parse_bus_off(const std::string& text) {
  const std::string usage = "flag --bus-off: '" + text + "' is not START_S:DURATION_S (e.g. 60:2.5)";
  const auto colon = text.find(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) throw UsageError(usage);
  BusOffFault f;
  try {
    size_t used = 0;
    f.start_s = std::stod(text.substr(0, colon), &used);
    if (used != colon) throw std::invalid_argument("start");
    f.duration_s = std::stod(text.substr(colon + 1), &used);
    if (used != text.size() - colon - 1) throw std::invalid_argument("duration");
  } catch (const std::exception&) {
    throw UsageError(usage);
  }
  if (!std::isfinite(f.start_s) || !std::isfinite(f.duration_s) || f.start_s < 0 || !(f.duration_s > 0) ||
      f.start_s + f.duration_s > 36000)
    throw UsageError("flag --bus-off: start >= 0, duration > 0, ending within 36000 s");
  return f;
}

// Flags that may repeat are taken out of argv here (Flags keeps one value per name).
std::vector<std::string> take_repeated(int& argc, char** argv, const std::string& flag) {
  std::vector<std::string> values;
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    if (argv[i] == flag) {
      if (i + 1 >= argc) throw UsageError("flag " + flag + " needs a value");
      values.emplace_back(argv[++i]);
    } else {
      argv[kept++] = argv[i];
    }
  }
  argc = kept;
  return values;
}

}  // namespace

int run_command(int argc, char** argv) {
  const std::vector<std::string> reboots = take_repeated(argc, argv, "--reboot");
  const std::vector<std::string> bus_offs = take_repeated(argc, argv, "--bus-off");
  const Flags flags(argc, argv,
                    {"strategy", "agents", "seed", "out", "name", "scale", "merge", "can", "time-cap", "bandwidth",
                     "loss", "duplicate", "reorder", "placement", "lidar-columns", "progress", "candump", "corrupt-paths", "stuck-after",
                     "completion-rule", "safety", "keyframe-transport"});
  if (flags.positionals().size() != 1)
    throw UsageError("expects one SCENARIO (rooms, loop, campus-patch, campus, garage, mesh:<file>)");
  RunOptions o;
  o.scenario.world = flags.positionals()[0];
  o.scenario.robots = static_cast<int>(flags.integer("agents", 3, 1, protocol::kMaxAgents));
  o.scenario.seed = flags.seed("seed", 1);
  o.scenario.size_scale = flags.number("scale", 1.0, 0.2, 2.0);
  if (flags.has("placement")) o.scenario.start_placement = parse_start_placement(flags.text("placement", ""), "placement");
  if (flags.has("lidar-columns"))
    o.scenario.lidar.horizontal_resolution_deg = 360.0 / static_cast<double>(flags.integer("lidar-columns", 360, 90, 3600));
  const std::string strategy = flags.text("strategy", "mui-tare");
  const auto s = server::parse_strategy(strategy);
  if (!s) throw UsageError("flag --strategy: unknown '" + strategy + "' (mui-tare, mtare, trust, smmr, tare)");
  o.strategy = *s;
  const std::string merge = flags.text("merge", "estimated");
  if (merge != "estimated" && merge != "oracle") throw UsageError("flag --merge: 'estimated' or 'oracle'");
  o.oracle_merge = merge == "oracle";
  const std::string safety = flags.text("safety", o.firmware_safety ? "on" : "off");
  if (safety != "on" && safety != "off") throw UsageError("flag --safety: 'on' or 'off'");
  o.firmware_safety = safety == "on";
  const std::string can = flags.text("can", "fd");
  if (can != "fd" && can != "classic") throw UsageError("flag --can: 'fd' or 'classic'");
  o.classic_can = can == "classic";
  const std::string transport = flags.text("keyframe-transport", "isotp");
  if (transport != "isotp" && transport != "stream") throw UsageError("flag --keyframe-transport: 'isotp' or 'stream'");
  if (transport == "stream" && o.classic_can) throw UsageError("flag --keyframe-transport stream needs CAN FD (--can fd)");
  o.keyframe_stream = transport == "stream";
  o.out_dir = flags.text("out", "runs");
  o.name = flags.text("name", "");
  o.time_cap_s = flags.number("time-cap", 1800, 1, 36000);
  o.bandwidth_bytes_per_s = static_cast<uint32_t>(flags.integer("bandwidth", 40000, 1000, 10000000));
  o.faults.seed = o.scenario.seed;
  o.faults.loss_probability = flags.number("loss", 0, 0, 0.9);
  o.faults.duplicate_probability = flags.number("duplicate", 0, 0, 0.9);
  o.faults.reorder_probability = flags.number("reorder", 0, 0, 0.9);
  o.path_corruption_probability = flags.number("corrupt-paths", 0, 0, 1);
  o.stuck.after_s = flags.number("stuck-after", o.stuck.after_s, 1, 36000);
  const auto rule = parse_completion_rule(flags.text("completion-rule", completion_rule_name(o.completion_rule)));
  if (!rule) throw UsageError("flag --completion-rule: 'cells' or 'targets'");
  o.completion_rule = *rule;
  for (const auto& r : reboots) o.reboots.push_back(parse_reboot(r));
  for (const auto& b : bus_offs) o.bus_offs.push_back(parse_bus_off(b));
  if (flags.has("candump")) {
    const std::string where = flags.text("candump", "");
    if (where.empty()) throw UsageError("flag --candump: a file, or 'report' for <report folder>/can.log");
    o.write_candump = true;
    if (where != "report") o.candump_path = where;
  }
  for (const auto& r : o.reboots)
    if (r.robot >= o.scenario.robots) throw UsageError("flag --reboot: no robot " + std::to_string(r.robot + 1));
  const std::string progress = flags.text("progress", "auto");
  if (progress != "auto" && progress != "off") throw UsageError("flag --progress: 'auto' or 'off'");
  o.progress = progress == "auto";

  std::fprintf(stderr, "muitare-sim run: %s, %d agents, %s%s, seed %llu\n", o.scenario.world.c_str(), o.scenario.robots,
               server::to_string(o.strategy), o.oracle_merge ? " (oracle merge)" : "",
               static_cast<unsigned long long>(o.scenario.seed));
  const RunOutcome out = run_simulation(o);
  for (const auto& p : out.problems) std::fprintf(stderr, "muitare-sim run: warning: %s\n", p.c_str());
  const auto& r = out.report;
  std::printf("run %s: %s after %.0f s simulated (%.1f s wall, %.1fx real time)\n", out.dir.c_str(),
              r.end_reason.c_str(), r.sim_time_s, r.wall_time_s, r.sim_time_s / std::max(1e-9, r.wall_time_s));
  if (r.explored_volume_m3 && r.explorable_volume_m3)
    std::printf("  explored %.0f of %.0f m3 (%.1f%%), %zu merges (%d wrong)\n", *r.explored_volume_m3,
                *r.explorable_volume_m3, 100.0 * *r.explored_volume_m3 / std::max(1e-9, *r.explorable_volume_m3),
                r.merges.size(), r.wrong_merges);
  if (!o.oracle_merge) std::printf("  merge %s\n", server::describe(out.merge_candidates).c_str());
  if (r.extra.contains("problems"))
    for (const auto& p : r.extra["problems"]) std::printf("  %s\n", p.get<std::string>().c_str());
  std::printf("  report: %s/summary.json\n", out.dir.c_str());
  const bool written = out.problems.empty() || out.problems.front().rfind("cannot create", 0) != 0;
  return written ? 0 : 1;
}

}  // namespace muitare::sim::cli
