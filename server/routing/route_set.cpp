#include "server/routing/route_set.hpp"

#include <algorithm>

namespace muitare::routing {

RouteSet::RouteSet(CostView cost, std::vector<int> depots, bool closed)
    : cost_(cost), depots_(std::move(depots)), closed_(closed) {
  const int k = static_cast<int>(depots_.size());
  seq_.resize(k);
  forward_.resize(k);
  backward_.resize(k);
  length_.assign(k, 0.0);
  route_of_.assign(cost_.n, -1);
  position_of_.assign(cost_.n, -1);
  for (int r = 0; r < k; ++r) {
    seq_[r] = {depots_[r]};
    rebuild(r);
  }
}

void RouteSet::assign(const std::vector<std::vector<int>>& routes) {
  std::fill(route_of_.begin(), route_of_.end(), -1);
  for (int r = 0; r < num_routes(); ++r) {
    std::vector<int> s{depots_[r]};
    if (r < static_cast<int>(routes.size())) s.insert(s.end(), routes[r].begin(), routes[r].end());
    seq_[r] = std::move(s);
    rebuild(r);
  }
}

void RouteSet::set_sequence(int r, std::vector<int> sequence) {
  for (size_t i = 1; i < seq_[r].size(); ++i) {
    if (route_of_[seq_[r][i]] == r) route_of_[seq_[r][i]] = -1;
  }
  seq_[r] = std::move(sequence);
  rebuild(r);
}

void RouteSet::rebuild(int r) {
  const auto& s = seq_[r];
  auto& f = forward_[r];
  auto& b = backward_[r];
  f.resize(s.size());
  b.resize(s.size());
  f[0] = 0.0;
  b[0] = 0.0;
  for (size_t i = 1; i < s.size(); ++i) {
    f[i] = f[i - 1] + cost_(s[i - 1], s[i]);
    b[i] = b[i - 1] + cost_(s[i], s[i - 1]);
    route_of_[s[i]] = r;
    position_of_[s[i]] = static_cast<int>(i);
  }
  length_[r] = f.back() + closing_cost(r, s.back());
}

double RouteSet::max_length() const {
  double m = 0.0;
  for (double l : length_) m = std::max(m, l);
  return m;
}

double RouteSet::total_length() const {
  double t = 0.0;
  for (double l : length_) t += l;
  return t;
}

int RouteSet::longest_route() const {
  int best = 0;
  for (int r = 1; r < num_routes(); ++r) {
    if (length_[r] > length_[best]) best = r;
  }
  return best;
}

std::vector<int> RouteSet::compose_sequence(const Segment* segments, int count) const {
  std::vector<int> out;
  for (int i = 0; i < count; ++i) {
    const Segment& s = segments[i];
    if (s.a > s.b) continue;
    const auto& q = seq_[s.route];
    if (s.reversed) {
      for (int p = s.b; p >= s.a; --p) out.push_back(q[p]);
    } else {
      out.insert(out.end(), q.begin() + s.a, q.begin() + s.b + 1);
    }
  }
  return out;
}

std::vector<std::vector<int>> RouteSet::customers() const {
  std::vector<std::vector<int>> out(seq_.size());
  for (size_t r = 0; r < seq_.size(); ++r) out[r].assign(seq_[r].begin() + 1, seq_[r].end());
  return out;
}

void RouteSet::remove(int node) {
  const int r = route_of_[node];
  if (r < 0) return;
  seq_[r].erase(seq_[r].begin() + position_of_[node]);
  route_of_[node] = -1;
  position_of_[node] = -1;
  rebuild(r);
}

void RouteSet::insert(int node, int r, int after) {
  seq_[r].insert(seq_[r].begin() + after + 1, node);
  rebuild(r);
}

}  // namespace muitare::routing
