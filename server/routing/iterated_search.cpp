#include "server/routing/iterated_search.hpp"

#include <algorithm>
#include <cmath>

#include "server/routing/local_search.hpp"

namespace muitare::routing {

SearchOutcome iterated_search(const SearchContext& ctx, const std::vector<int>& depots, bool closed,
                              const std::vector<std::vector<int>>& initial, const SearchParams& params,
                              const SearchBudget& budget, uint64_t seed) {
  using Clock = std::chrono::steady_clock;
  const Deadline deadline(budget.start + std::chrono::milliseconds(budget.time_limit_ms));
  Rng rng(seed);
  SearchContext local_ctx = ctx;
  local_ctx.granularity = params.granularity;
  const RuinRecreate perturb(local_ctx, params.ruin);
  LocalSearch ls(local_ctx);

  RouteSet current(ctx.cost, depots, closed);
  current.assign(initial);
  std::vector<int> missing;
  for (int u : ctx.customers) {
    if (current.route_of(u) < 0) missing.push_back(u);
  }
  std::vector<int> touched;
  perturb.recreate(current, missing, rng, touched);
  perturb.fill_empty_routes(current, touched);
  ls.run(current, rng, deadline);

  SearchOutcome out;
  RouteSet best = current;
  Objective best_obj = objective(best);
  const double k = static_cast<double>(depots.size());
  const double weight = params.total_weight / k;
  auto score = [&](const RouteSet& rs) { return rs.max_length() + weight * rs.total_length(); };
  double current_score = score(current);
  const double mean_arc = current.total_length() / std::max<size_t>(1, ctx.customers.size());
  // A warm start is already a good plan: anneal from a cooler start so the search refines it instead of
  // walking away from it early.
  size_t warm_customers = 0;
  for (const auto& r : initial) warm_customers += r.size();
  const bool warm = warm_customers * 2 > ctx.customers.size();
  const double t0 = (warm ? params.warm_start_temperature : params.start_temperature) * mean_arc;
  const double cooling = params.end_temperature / params.start_temperature;
  const double total_ms = std::max(1, budget.time_limit_ms);

  // Small problems converge long before a planner's budget ends: stop after a long run without a new best.
  const int stall_limit = std::max(params.min_stall_iterations,
                                   params.stall_iterations_per_customer * static_cast<int>(ctx.customers.size()));
  int last_improvement = 0;
  if (ctx.customers.size() >= 2) {
    while (true) {
      if (budget.max_iterations > 0 && out.iterations >= budget.max_iterations) break;
      if (out.iterations - last_improvement > stall_limit) break;
      if (deadline.passed()) break;
      double progress;
      if (budget.max_iterations > 0) {
        progress = static_cast<double>(out.iterations) / budget.max_iterations;
      } else {
        progress = std::chrono::duration<double, std::milli>(Clock::now() - budget.start).count() / total_ms;
      }
      progress = std::clamp(progress, 0.0, 1.0);
      const double temperature = t0 * std::pow(cooling, progress);
      RouteSet candidate = current;
      const std::vector<int> touched_now = perturb.apply(candidate, rng);
      ls.run(candidate, rng, deadline, &touched_now);
      ++out.iterations;
      const double cand_score = score(candidate);
      const double u = std::uniform_real_distribution<double>(1e-12, 1.0)(rng);
      if (cand_score < current_score - temperature * std::log(u)) {
        current = std::move(candidate);
        current_score = cand_score;
        const Objective obj = objective(current);
        if (better(obj, best_obj)) {
          best = current;
          best_obj = obj;
          last_improvement = out.iterations;
        }
      }
    }
  }
  out.routes = best.customers();
  return out;
}

std::vector<std::vector<int>> polish(const SearchContext& ctx, const std::vector<int>& depots, bool closed,
                                     const std::vector<std::vector<int>>& routes, uint64_t seed) {
  Rng rng(seed);
  RouteSet rs(ctx.cost, depots, closed);
  rs.assign(routes);
  LocalSearch ls(ctx);
  ls.run(rs, rng, Deadline());
  return rs.customers();
}

}  // namespace muitare::routing
