// bench-budget: the bus load model of budgets.yaml (tools/budget/model/bus_load_model.hpp). Prints
//   BENCH budget.bus_model.<fd|classic>.agent_pct   <pct> %      one agent's share of the bus
//   BENCH budget.bus_model.<fd|classic>.n<N>        <pct> %      N = 1..8 agents
//   BENCH budget.bus_model.<fd|classic>.max_agents_50pct <n> agents
//   BENCH budget.bus_model.<fd|classic>.frames_per_chunk <n> frames
// Deterministic (no clock): the figures depend only on the options and the protocol.
// Options: --bandwidth B/s (keyframe budget per agent, default 40000), --pose-hz, --path-hz.
// MUITARE_BENCH_ONLY (a name prefix) selects lines.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "tools/budget/model/bus_load_model.hpp"

namespace {

std::string g_only;
void report(const std::string& name, double value, const char* unit) {
  const std::string full = "budget.bus_model." + name;
  if (full.rfind(g_only, 0) == 0) std::printf("BENCH %s %.6g %s\n", full.c_str(), value, unit);
}

bool parse_number(const char* text, double lo, double hi, double* out) {
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || !(v >= lo && v <= hi)) return false;
  *out = v;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace muitare::budget;
  if (const char* o = std::getenv("MUITARE_BENCH_ONLY")) g_only = o;
  BusTrafficConfig base;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    double v = 0;
    const bool has_value = i + 1 < argc;
    if (flag == "--bandwidth" && has_value && parse_number(argv[i + 1], 0, 1e7, &v)) {
      base.keyframe_bytes_per_s = static_cast<uint32_t>(v);
    } else if (flag == "--pose-hz" && has_value && parse_number(argv[i + 1], 0, 1000, &v)) {
      base.pose_hz = v;
    } else if (flag == "--path-hz" && has_value && parse_number(argv[i + 1], 0, 100, &v)) {
      base.path_hz = v;
    } else {
      std::fprintf(stderr, "bench-budget: bad argument '%s' (--bandwidth B/s, --pose-hz HZ, --path-hz HZ)\n", argv[i]);
      return 2;
    }
    ++i;
  }
  for (const bool classic : {false, true}) {
    BusTrafficConfig cfg = base;
    cfg.classic = classic;
    const std::string kind = classic ? "classic." : "fd.";
    const BusLoad one = bus_load(cfg, 1);
    report(kind + "agent_pct", one.load_percent, "%");
    for (int n = 1; n <= 8; ++n) report(kind + "n" + std::to_string(n), bus_load(cfg, n).load_percent, "%");
    report(kind + "max_agents_50pct", max_agents_within(cfg, 50.0), "agents");
    report(kind + "frames_per_chunk", one.per_agent.frames_per_chunk, "frames");
  }
  return 0;
}
