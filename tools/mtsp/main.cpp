// muitare-mtsp INSTANCE.tsp --m M [--time-limit-ms T] [--seed S] [--max-iterations N]
// Solves a TSPLIB instance as a min-max mTSP in the benchmark convention (depot = node 1, M closed tours
// from node 1, every salesman visits at least one node, real Euclidean distances) and prints one JSON
// object: {"minmax", "total", "tours": [[1, ..., 1], ...], "ms", "status", "iterations", ...}.
// Errors: a message on stderr and exit code 2 (usage) or 1 (unreadable or malformed instance).
#include <charconv>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <string_view>

#include "server/routing/mdvrp.hpp"
#include "server/routing/tsplib/tsplib.hpp"

namespace {

constexpr const char* kUsage =
    "usage: muitare-mtsp INSTANCE.tsp --m M [--time-limit-ms T] [--seed S] [--max-iterations N]\n"
    "  M: salesmen, 1..DIMENSION-1; T: milliseconds, 0..3600000 (default 1000); S: unsigned 64-bit seed\n";

template <typename T>
bool parse_number(std::string_view s, T& out) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return !s.empty() && r.ec == std::errc() && r.ptr == s.data() + s.size();
}

int usage_error(const std::string& what) {
  std::cerr << "muitare-mtsp: " << what << "\n" << kUsage;
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string path;
  long m = -1;
  long time_limit_ms = 1000;
  uint64_t seed = 1;
  long max_iterations = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    auto value = [&](std::string_view flag) -> const char* {
      if (i + 1 >= argc) return nullptr;
      (void)flag;
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return 0;
    } else if (a == "--m" || a == "--time-limit-ms" || a == "--seed" || a == "--max-iterations") {
      const char* v = value(a);
      if (!v) return usage_error(std::string(a) + " needs a value");
      bool ok = false;
      if (a == "--m") ok = parse_number(v, m) && m >= 1;
      if (a == "--time-limit-ms") ok = parse_number(v, time_limit_ms) && time_limit_ms >= 0 && time_limit_ms <= 3600000;
      if (a == "--seed") ok = parse_number(v, seed);
      if (a == "--max-iterations") ok = parse_number(v, max_iterations) && max_iterations >= 0 && max_iterations <= 100000000;
      if (!ok) return usage_error("bad value '" + std::string(v) + "' for " + std::string(a));
    } else if (!a.empty() && a[0] == '-') {
      return usage_error("unknown option " + std::string(a));
    } else if (path.empty()) {
      path = std::string(a);
    } else {
      return usage_error("more than one instance given");
    }
  }
  if (path.empty()) return usage_error("no instance given");
  if (m < 1) return usage_error("--m is required");

  std::ifstream file(path, std::ios::binary);
  if (!file) {
    std::cerr << "muitare-mtsp: cannot open " << path << "\n";
    return 1;
  }
  std::stringstream text;
  text << file.rdbuf();
  const auto parsed = muitare::routing::tsplib::parse(text.str());
  if (!parsed.ok) {
    std::cerr << "muitare-mtsp: " << path << ": " << parsed.error << "\n";
    return 1;
  }
  const int n = static_cast<int>(parsed.instance.x.size());
  if (m > n - 1) return usage_error("--m " + std::to_string(m) + " exceeds the " + std::to_string(n - 1) + " non-depot nodes");

  muitare::routing::Problem p;
  p.num_nodes = n;
  p.cost = muitare::routing::tsplib::euclidean_matrix(parsed.instance);
  p.depots.assign(m, 0);  // TSPLIB node 1
  p.closed_tours = true;
  p.nonempty_routes = true;
  p.time_limit_ms = static_cast<int>(time_limit_ms);
  p.max_iterations = static_cast<int>(max_iterations);
  p.seed = seed;
  const auto sol = muitare::routing::solve(p);
  if (sol.status != muitare::routing::SolveStatus::kOptimal && sol.status != muitare::routing::SolveStatus::kFeasible) {
    std::cerr << "muitare-mtsp: solver: " << to_string(sol.status) << ": " << sol.message << "\n";
    return 1;
  }
  nlohmann::json tours = nlohmann::json::array();
  for (const auto& route : sol.routes) {
    nlohmann::json t = nlohmann::json::array({1});
    for (int node : route) t.push_back(node + 1);
    t.push_back(1);
    tours.push_back(t);
  }
  nlohmann::json out = {{"instance", parsed.instance.name},
                        {"m", m},
                        {"minmax", sol.minmax_cost},
                        {"total", sol.total_cost},
                        {"tours", tours},
                        {"ms", sol.ms},
                        {"status", to_string(sol.status)},
                        {"iterations", sol.iterations},
                        {"seed", seed}};
  std::cout << out.dump() << "\n";
  return 0;
}
