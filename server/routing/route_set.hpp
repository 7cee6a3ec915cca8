// The working state of the search: one node sequence per vehicle with prefix costs, so that any move that
// re-joins a few (possibly reversed) segments of existing routes is costed in O(number of segments),
// also on asymmetric costs (a reversed segment is priced with the backward prefix sums).
#pragma once

#include <cstddef>
#include <vector>

namespace muitare::routing {

// Read-only view of the n*n row-major cost matrix.
struct CostView {
  const double* data = nullptr;
  int n = 0;
  double operator()(int from, int to) const { return data[static_cast<size_t>(from) * n + to]; }
};

// A piece of route r: positions a..b of its sequence (position 0 is the depot), optionally traversed
// backwards. Empty when a > b.
struct Segment {
  int route;
  int a;
  int b;
  bool reversed = false;
};

class RouteSet {
 public:
  RouteSet(CostView cost, std::vector<int> depots, bool closed);

  // Replaces every route; routes[r] lists the customers of vehicle r in visiting order.
  void assign(const std::vector<std::vector<int>>& routes);
  // Replaces route r by the given sequence (position 0 must be its depot).
  void set_sequence(int r, std::vector<int> sequence);

  int num_routes() const { return static_cast<int>(seq_.size()); }
  const std::vector<int>& sequence(int r) const { return seq_[r]; }
  int last_position(int r) const { return static_cast<int>(seq_[r].size()) - 1; }
  int depot(int r) const { return depots_[r]; }
  bool closed() const { return closed_; }
  const CostView& cost() const { return cost_; }

  double length(int r) const { return length_[r]; }
  double max_length() const;
  double total_length() const;
  int longest_route() const;

  // Where a customer is: its route and position (>= 1); route -1 when it is not in any route.
  int route_of(int node) const { return route_of_[node]; }
  int position_of(int node) const { return position_of_[node]; }

  // Cost of the arcs inside a segment, in its traversal direction.
  double segment_cost(const Segment& s) const {
    if (s.a >= s.b) return 0.0;
    const auto& p = s.reversed ? backward_[s.route] : forward_[s.route];
    return p[s.b] - p[s.a];
  }
  int segment_first(const Segment& s) const { return seq_[s.route][s.reversed ? s.b : s.a]; }
  int segment_last(const Segment& s) const { return seq_[s.route][s.reversed ? s.a : s.b]; }

  // Length of the route of vehicle `target` made of these segments in order (the first one starts at
  // the target's depot), including the return arc for closed tours.
  // Inline: this is the innermost call of the local search.
  double compose_length(int target, const Segment* segments, int count) const {
    double total = 0.0;
    int last = -1;
    for (int i = 0; i < count; ++i) {
      const Segment& s = segments[i];
      if (s.a > s.b) continue;
      if (last >= 0) total += cost_(last, segment_first(s));
      total += segment_cost(s);
      last = segment_last(s);
    }
    return total + closing_cost(target, last);
  }
  // The node sequence of that route.
  std::vector<int> compose_sequence(const Segment* segments, int count) const;

  // Cost of closing a route that ends at `last` (0 for open paths and empty routes).
  double closing_cost(int r, int last) const {
    return (closed_ && last != depots_[r]) ? cost_(last, depots_[r]) : 0.0;
  }

  std::vector<std::vector<int>> customers() const;
  // Removes a customer from its route (used by the ruin step).
  void remove(int node);
  // Inserts a customer after position `after` of route r.
  void insert(int node, int r, int after);

 private:
  void rebuild(int r);

  CostView cost_;
  std::vector<int> depots_;
  bool closed_;
  std::vector<std::vector<int>> seq_;
  std::vector<std::vector<double>> forward_;   // forward_[r][i]: cost of seq[0..i] traversed forwards
  std::vector<std::vector<double>> backward_;  // backward_[r][i]: cost of seq[0..i] traversed backwards
  std::vector<double> length_;
  std::vector<int> route_of_;
  std::vector<int> position_of_;
};

}  // namespace muitare::routing
