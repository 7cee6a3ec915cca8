// Perturbation for the iterated search: remove strings of customers that lie close together (adjacent
// string removal of SISR, Christiaens & Vanden Berghe 2020) and put them back by cheapest insertion under
// the min-max criterion, with "blinks" (a position is skipped with a small probability) for diversity.
#pragma once

#include <vector>

#include "server/routing/route_set.hpp"
#include "server/routing/search_context.hpp"

namespace muitare::routing {

struct RuinParams {
  double average_removed = 10;  // mean number of customers removed per ruin (SISR's c-bar)
  int max_string = 10;          // longest string removed from one route (SISR's L-max)
  double blink_rate = 0.01;
  double longest_route_bias = 0.5;  // probability that the ruin is centred on the longest route
};

class RuinRecreate {
 public:
  RuinRecreate(const SearchContext& ctx, RuinParams params) : ctx_(ctx), params_(params) {}

  // Ruins and rebuilds `routes`; returns the customers whose predecessor or successor changed.
  std::vector<int> apply(RouteSet& routes, Rng& rng) const;

  // Inserts the given unrouted customers one by one (also the construction heuristic); appends the
  // customers whose neighbours changed to `touched`.
  void recreate(RouteSet& routes, std::vector<int> removed, Rng& rng, std::vector<int>& touched) const;

  // With nonempty routes required, gives every empty route one customer taken from a route that keeps
  // at least one, choosing the transfer that raises the longest route least.
  void fill_empty_routes(RouteSet& routes, std::vector<int>& touched) const;

 private:
  std::vector<int> ruin(RouteSet& routes, Rng& rng, std::vector<int>& touched) const;

  const SearchContext& ctx_;
  RuinParams params_;
};

}  // namespace muitare::routing
