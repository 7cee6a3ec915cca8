// Local search for the min-max objective: relocate (strings of 1-3, optionally reversed, within and
// between routes), string swap / cross-exchange (1-3 by 1-3) between routes, 2-opt within a route and
// 2-opt* (tail exchange, plain and reversed) between routes, all restricted to granular neighbour lists.
//
// A move touching routes A and B is taken when it lowers max(len A, len B), or keeps that maximum and
// lowers len A + len B. This strictly decreases the descending-sorted vector of route lengths, so the
// longest route never grows, the search cannot cycle, and routes that are not the longest still get
// shorter (which frees room to unload the longest one later).
#pragma once

#include <vector>

#include "server/routing/route_set.hpp"
#include "server/routing/search_context.hpp"

namespace muitare::routing {

class LocalSearch {
 public:
  explicit LocalSearch(const SearchContext& ctx) : ctx_(ctx) {}

  // Improves `routes` until no move helps or the deadline passes. Returns the number of moves applied.
  // A work queue holds the customers to examine: at first `start` (null: every customer), then the
  // customers whose neighbours a move changed (the ends of every re-joined segment). This keeps the
  // cost of a search after a small perturbation proportional to the perturbation, not to n.
  int run(RouteSet& routes, Rng& rng, const Deadline& deadline, const std::vector<int>* start = nullptr);

 private:
  bool try_node(RouteSet& rs, int u);
  bool try_relocate(RouteSet& rs, int ru, int s, int e, int rv, int p);
  bool try_swap(RouteSet& rs, int ru, int s1, int e1, int rv, int s2, int e2);
  bool try_two_opt(RouteSet& rs, int r, int i, int j);
  bool try_tail_exchange(RouteSet& rs, int ru, int i, int rv, int j);
  bool apply_if_better(RouteSet& rs, int ra, const Segment* sa, int na, int rb, const Segment* sb, int nb);
  bool apply_if_better(RouteSet& rs, int r, const Segment* s, int n);

  void activate(int node);
  void activate_ends(const RouteSet& rs, const Segment* s, int n);

  const SearchContext& ctx_;
  std::vector<int> queue_;      // customers to examine, FIFO from head_
  size_t head_ = 0;
  std::vector<char> queued_;    // per node: in queue_ after head_
};

}  // namespace muitare::routing
