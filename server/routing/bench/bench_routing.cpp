// bench-routing: gap of the min-max solver to the LKH-3 best-known min-max values on the TSPLIB mTSP set.
// Instances of at most 100 nodes run at 100 ms, larger ones at 1 s, each for a few seeds; prints
//   BENCH routing.gap.<instance>.m<M> <pct> %       (mean over seeds)
//   BENCH routing.gap_mean.le100_100ms <pct> %      (instances <= 100 nodes, m in {3,5,7,10})
//   BENCH routing.gap_mean.150to318_1s <pct> %      (instances of 150-318 nodes, every m)
//   BENCH routing.explore.n<N>.k<K>.it<I>.gap <pct> %     (open paths from K distinct depots, slightly
//         asymmetric costs, as the global planner uses it: gap of an I-iteration solve to a 4000-iteration one)
//   BENCH routing.explore.n<N>.k<K>.it<I>.cpu_ms <ms> ms  (median thread CPU time of that solve)
//   BENCH routing.replan.n120.k3.it50.{cold,warm}.gap <pct> %  (replanning after 5 of 120 cells changed:
//         50 iterations from scratch vs warm-started from the previous plan, gap to a 4000-iteration solve)
// The explore and replan cases use iteration budgets and CPU time, not wall-clock limits, so that their
// figures do not depend on how loaded the (shared) machine is.
// Data: --data DIR or $MUITARE_REFERENCE_DATA (DIR/mtsp/best-known-minmax.csv and DIR/mtsp/instances).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "server/routing/mdvrp.hpp"
#include "server/routing/tsplib/tsplib.hpp"

namespace {

struct Row {
  std::string instance;
  int m = 0;
  double best_known = 0;
};

bool read_file(const std::string& path, std::string& out) {
  std::ifstream f(path);
  if (!f) return false;
  std::stringstream ss;
  ss << f.rdbuf();
  out = ss.str();
  return true;
}

// A benchmark name is run when it and the MUITARE_BENCH_ONLY prefix agree on their common start.
bool wanted(const std::string& only, const std::string& name) {
  return name.rfind(only, 0) == 0 || only.rfind(name, 0) == 0;
}

muitare::routing::Problem explore_like(int cells, int agents, uint64_t seed);

double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

// Solves with an iteration budget (the clock limit is only a safety net).
muitare::routing::Solution solve_iterations(muitare::routing::Problem p, int iterations) {
  p.max_iterations = iterations;
  p.time_limit_ms = 60000;
  return muitare::routing::solve(p);
}

// The global planner replans about once a second; between two calls a few cells get explored and a few
// new ones appear. Model: 5 cells of the previous problem are replaced by new ones (same node ids).
void replan_bench(const std::string& only) {
  const std::string base = "routing.replan.n120.k3.it50";
  if (!only.empty() && !wanted(only, base)) return;
  const int instances = 5;
  double cold_gap = 0, warm_gap = 0;
  for (int i = 0; i < instances; ++i) {
    const auto before = explore_like(120, 3, 300 + i);
    const auto previous = solve_iterations(before, 2000);
    auto after = explore_like(120, 3, 300 + i);
    const auto fresh = explore_like(120, 3, 900 + i);
    const int n = after.num_nodes;
    std::vector<char> replaced(n, 0);
    for (int k = 0; k < 5; ++k) replaced[(k * 37 + i * 11) % 120] = 1;
    for (int a = 0; a < n; ++a) {
      for (int b = 0; b < n; ++b) {
        if (replaced[a] || replaced[b]) after.cost[a * n + b] = fresh.cost[a * n + b];
      }
    }
    const double ref = solve_iterations(after, 4000).minmax_cost;
    auto cold = after;
    auto warm = cold;
    for (const auto& route : previous.routes) {
      warm.warm_start.emplace_back();
      for (int u : route) {
        if (!replaced[u]) warm.warm_start.back().push_back(u);
      }
    }
    cold_gap += 100.0 * (solve_iterations(cold, 50).minmax_cost - ref) / ref;
    warm_gap += 100.0 * (solve_iterations(warm, 50).minmax_cost - ref) / ref;
  }
  std::cout << "BENCH " << base << ".cold.gap " << cold_gap / instances << " %\n";
  std::cout << "BENCH " << base << ".warm.gap " << warm_gap / instances << " %\n";
  std::cout.flush();
}

// Cells of a 120 m x 80 m floor and K agents; travel costs Euclidean x (1 + up to 20% one-way detour),
// like A* distances on a roadmap with ramps.
muitare::routing::Problem explore_like(int cells, int agents, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(0, 120), uy(0, 80), detour(0, 0.2);
  const int n = cells + agents;
  std::vector<double> x(n), y(n);
  for (int i = 0; i < n; ++i) {
    x[i] = ux(rng);
    y[i] = uy(rng);
  }
  muitare::routing::Problem p;
  p.num_nodes = n;
  p.cost.assign(static_cast<size_t>(n) * n, 0.0);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i != j) p.cost[i * n + j] = std::hypot(x[i] - x[j], y[i] - y[j]) * (1.0 + detour(rng));
    }
  }
  for (int a = 0; a < agents; ++a) p.depots.push_back(cells + a);
  p.closed_tours = false;
  p.seed = seed;
  return p;
}

void explore_bench(const std::string& only) {
  struct Case {
    int cells;
    int agents;
  };
  for (const Case c : {Case{40, 3}, Case{120, 3}, Case{120, 10}}) {
    const std::string base = "routing.explore.n" + std::to_string(c.cells) + ".k" + std::to_string(c.agents);
    if (!only.empty() && !wanted(only, base)) continue;
    const int instances = 5;
    std::vector<muitare::routing::Problem> problems;
    std::vector<double> reference;
    for (int i = 0; i < instances; ++i) {
      problems.push_back(explore_like(c.cells, c.agents, 100 + i));
      reference.push_back(solve_iterations(problems.back(), 4000).minmax_cost);
    }
    for (int iterations : {10, 50, 200}) {
      double gap = 0;
      std::vector<double> ms;
      for (int i = 0; i < instances; ++i) {
        const double t0 = thread_cpu_ms();
        const auto sol = solve_iterations(problems[i], iterations);
        ms.push_back(thread_cpu_ms() - t0);
        gap += 100.0 * (sol.minmax_cost - reference[i]) / reference[i];
      }
      std::sort(ms.begin(), ms.end());
      const std::string name = base + ".it" + std::to_string(iterations);
      std::cout << "BENCH " << name << ".gap " << gap / instances << " %\n";
      std::cout << "BENCH " << name << ".cpu_ms " << ms[ms.size() / 2] << " ms\n";
      std::cout.flush();
    }
  }
}


}  // namespace

int main(int argc, char** argv) {
  std::string data;
  int seeds = 3;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc) {
      data = argv[++i];
    } else if (a == "--seeds" && i + 1 < argc) {
      seeds = std::max(1, std::atoi(argv[++i]));
    } else {
      std::cerr << "usage: bench-routing [--data DIR] [--seeds N]\n";
      return 2;
    }
  }
  if (data.empty()) {
    const char* env = std::getenv("MUITARE_REFERENCE_DATA");
    if (env) data = env;
  }
  const char* only_env = std::getenv("MUITARE_BENCH_ONLY");
  const std::string only = only_env ? only_env : "";
  if (!only.empty() && !wanted(only, "routing.")) return 0;
  explore_bench(only);
  replan_bench(only);
  if (data.empty()) {
    std::cerr << "bench-routing: no data: pass --data DIR or set MUITARE_REFERENCE_DATA (expects DIR/mtsp)\n";
    return 0;
  }
  std::string csv;
  if (!read_file(data + "/mtsp/best-known-minmax.csv", csv)) {
    std::cerr << "bench-routing: cannot read " << data << "/mtsp/best-known-minmax.csv; skipping\n";
    return 0;
  }
  std::vector<Row> rows;
  std::istringstream lines(csv);
  std::string line;
  std::getline(lines, line);  // header
  while (std::getline(lines, line)) {
    std::istringstream f(line);
    Row r;
    std::string m;
    std::string v;
    if (!std::getline(f, r.instance, ',') || !std::getline(f, m, ',') || !std::getline(f, v, ',')) continue;
    r.m = std::atoi(m.c_str());
    r.best_known = std::atof(v.c_str());
    if (r.m > 0 && r.best_known > 0) rows.push_back(r);
  }
  double sum_small = 0, sum_large = 0;
  int n_small = 0, n_large = 0;
  std::map<std::string, muitare::routing::tsplib::Instance> cache;
  for (const Row& row : rows) {
    const std::string name = "routing.gap." + row.instance + ".m" + std::to_string(row.m);
    const bool in_small_mean_m = row.m == 3 || row.m == 5 || row.m == 7 || row.m == 10;
    if (!only.empty() && !wanted(only, name) && !wanted(only, "routing.gap_mean")) continue;
    if (!cache.count(row.instance)) {
      std::string text;
      if (!read_file(data + "/mtsp/instances/" + row.instance + ".tsp", text)) {
        std::cerr << "bench-routing: missing instance " << row.instance << "\n";
        continue;
      }
      const auto parsed = muitare::routing::tsplib::parse(text);
      if (!parsed.ok) {
        std::cerr << "bench-routing: " << row.instance << ": " << parsed.error << "\n";
        continue;
      }
      cache[row.instance] = parsed.instance;
    }
    const auto& inst = cache[row.instance];
    const int n = static_cast<int>(inst.x.size());
    muitare::routing::Problem p;
    p.num_nodes = n;
    p.cost = muitare::routing::tsplib::euclidean_matrix(inst);
    p.depots.assign(row.m, 0);
    p.closed_tours = true;
    p.nonempty_routes = true;
    p.time_limit_ms = n <= 100 ? 100 : 1000;
    double gap_sum = 0;
    double ms_sum = 0;
    for (int s = 1; s <= seeds; ++s) {
      p.seed = static_cast<uint64_t>(s);
      const auto sol = muitare::routing::solve(p);
      gap_sum += 100.0 * (sol.minmax_cost - row.best_known) / row.best_known;
      ms_sum += sol.ms;
    }
    const double gap = gap_sum / seeds;
    std::cout << "BENCH " << name << " " << gap << " %\n";
    std::cerr << "# " << row.instance << " m=" << row.m << " mean ms " << ms_sum / seeds << "\n";
    if (n <= 100 && in_small_mean_m) {
      sum_small += gap;
      ++n_small;
    } else if (n >= 150 && n <= 318) {
      sum_large += gap;
      ++n_large;
    }
    std::cout.flush();
  }
  if (n_small > 0) std::cout << "BENCH routing.gap_mean.le100_100ms " << sum_small / n_small << " %\n";
  if (n_large > 0) std::cout << "BENCH routing.gap_mean.150to318_1s " << sum_large / n_large << " %\n";
  return 0;
}
