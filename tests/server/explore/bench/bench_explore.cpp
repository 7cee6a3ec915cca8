// bench-explore: planner runtime per call on a large synthetic world with 3 agents (cooperative), and the
// keyframe replay cost a merge pays. Prints "BENCH explore.<name> <value> <unit>"; MUITARE_BENCH_ONLY
// (a name prefix) skips the rest. Options: --time S (simulated seconds, default 200).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "../synthetic_world.hpp"

using namespace muitare::explore;

namespace {
const char* only() {
  const char* o = std::getenv("MUITARE_BENCH_ONLY");
  return o ? o : "";
}
// Whether a name (or a group of names) "explore.<name>..." can match the prefix asked for.
bool wanted(const std::string& name) {
  const std::string full = "explore." + name, o = only();
  return full.rfind(o, 0) == 0 || o.rfind(full, 0) == 0;
}
void print(const std::string& name, double v, const char* unit) {
  const std::string full = "explore." + name;
  if (full.rfind(only(), 0) == 0) std::printf("BENCH %s %.3f %s\n", full.c_str(), v, unit);
}
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}
}  // namespace

int main(int argc, char** argv) {
  double sim_time = 200;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--time") == 0) sim_time = std::atof(argv[i + 1]);
  if (!wanted("local") && !wanted("global") && !wanted("world") && !wanted("plan_") && !wanted("replay") &&
      !wanted("coverage") && !wanted("sim_time"))
    return 0;
  // 140 m x 130 m (the garage's footprint), 7 x 6 rooms with doors, a pillar grid every 8 m.
  const test::SyntheticWorld world = test::SyntheticWorld::deck(140, 130, 7, 6, 8);
  test::RunOptions o;
  o.starts = {{3, 3, 0}, {6, 3, 0}, {3, 6, 0}};
  o.mode = PlanMode::kCooperative;
  o.max_time_s = sim_time;
  std::vector<std::pair<Eigen::Isometry3d, std::vector<Eigen::Vector3f>>> scans;
  o.record = &scans;
  const test::RunResult r = test::run_exploration(world, o);
  print("local_median_ms", quantile(r.local_ms, 0.5), "ms");
  print("local_p99_ms", quantile(r.local_ms, 0.99), "ms");
  print("global_median_ms", quantile(r.global_ms, 0.5), "ms");
  print("global_p99_ms", quantile(r.global_ms, 0.99), "ms");
  print("world_median_ms", quantile(r.world_ms, 0.5), "ms");
  print("world_p99_ms", quantile(r.world_ms, 0.99), "ms");
  // The whole plan() call (world + global + local of all agents), wall and thread CPU time: the CPU figures
  // do not hold the time the call waited for a core on this shared machine.
  print("plan_wall_median_ms", quantile(r.plan_wall_ms, 0.5), "ms");
  print("plan_wall_p99_ms", quantile(r.plan_wall_ms, 0.99), "ms");
  print("plan_cpu_median_ms", quantile(r.plan_cpu_ms, 0.5), "ms");
  print("plan_cpu_p99_ms", quantile(r.plan_cpu_ms, 0.99), "ms");
  print("coverage_3agents", r.coverage, "fraction");
  print("sim_time_3agents", r.time_s, "s");
  if (wanted("replay")) {
    // A merge builds a fresh planner and replays every member's keyframes.
    size_t points = 0;
    for (const auto& s : scans) points += s.second.size();
    const auto t0 = std::chrono::steady_clock::now();
    SubmapPlanner fresh;
    for (const auto& [T, pts] : scans) fresh.add_scan(1, T, pts);
    fresh.set_agent_position(1, {3, 3, 1});
    const std::vector<AgentId> ids{1};
    (void)fresh.plan(0, ids, PlanMode::kCooperative);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    print("replay_keyframes", static_cast<double>(scans.size()), "keyframes");
    print("replay_total_ms", ms, "ms");
    print("replay_us_per_point", 1000.0 * ms / std::max<size_t>(1, points), "us");
  }
  return 0;
}
