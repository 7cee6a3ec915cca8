#include "server/routing/ruin_recreate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace muitare::routing {
namespace {

double uniform(Rng& rng) { return std::uniform_real_distribution<double>(0.0, 1.0)(rng); }
int uniform_int(Rng& rng, int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); }

// Cost added by inserting `node` after position p of route r.
double insertion_delta(const RouteSet& rs, int r, int p, int node) {
  const auto& s = rs.sequence(r);
  const CostView& c = rs.cost();
  const int prev = s[p];
  if (p + 1 < static_cast<int>(s.size())) {
    const int next = s[p + 1];
    return c(prev, node) + c(node, next) - c(prev, next);
  }
  return c(prev, node) + rs.closing_cost(r, node) - rs.closing_cost(r, prev);
}

}  // namespace

std::vector<int> RuinRecreate::ruin(RouteSet& rs, Rng& rng, std::vector<int>& touched) const {
  std::vector<int> removed;
  const int k = rs.num_routes();
  const double avg_route = static_cast<double>(ctx_.customers.size()) / k;
  const double string_cap = std::max(1.0, std::min<double>(params_.max_string, avg_route));
  const double max_strings = std::max(1.0, 4.0 * params_.average_removed / (1.0 + string_cap) - 1.0);
  const int strings = static_cast<int>(std::floor(uniform(rng) * max_strings)) + 1;

  int seed_node = ctx_.customers[uniform_int(rng, 0, static_cast<int>(ctx_.customers.size()) - 1)];
  if (uniform(rng) < params_.longest_route_bias) {
    const int r = rs.longest_route();
    if (rs.last_position(r) >= 1) seed_node = rs.sequence(r)[uniform_int(rng, 1, rs.last_position(r))];
  }
  std::vector<char> ruined(k, 0);
  int done = 0;
  for (int idx = -1; idx < static_cast<int>(ctx_.near[seed_node].size()) && done < strings; ++idx) {
    const int c = idx < 0 ? seed_node : ctx_.near[seed_node][idx];
    const int r = rs.route_of(c);
    if (r < 0 || ruined[r]) continue;
    const int size = rs.last_position(r);
    const int cap = std::min(size, static_cast<int>(string_cap));
    const int len = static_cast<int>(std::floor(uniform(rng) * cap)) + 1;
    const int pos = rs.position_of(c);
    // A string of `len` positions containing pos, within 1..size.
    const int lo = std::max(1, pos - len + 1);
    const int hi = std::min(pos, size - len + 1);
    const int start = uniform_int(rng, lo, hi);
    std::vector<int> seq = rs.sequence(r);
    removed.insert(removed.end(), seq.begin() + start, seq.begin() + start + len);
    if (start - 1 >= 1) touched.push_back(seq[start - 1]);
    if (start + len <= size) touched.push_back(seq[start + len]);
    seq.erase(seq.begin() + start, seq.begin() + start + len);
    rs.set_sequence(r, std::move(seq));
    ruined[r] = 1;
    ++done;
  }
  return removed;
}

void RuinRecreate::recreate(RouteSet& rs, std::vector<int> removed, Rng& rng, std::vector<int>& touched) const {
  // Order: random, far from the depots first, or close first (SISR uses a similar mix).
  const double pick = uniform(rng);
  if (pick < 0.5) {
    std::shuffle(removed.begin(), removed.end(), rng);
  } else {
    std::vector<double> key(ctx_.cost.n, std::numeric_limits<double>::infinity());
    for (int u : removed) {
      for (int r = 0; r < rs.num_routes(); ++r) key[u] = std::min(key[u], ctx_.cost(rs.depot(r), u));
    }
    const bool far_first = pick < 0.8;
    std::stable_sort(removed.begin(), removed.end(),
                     [&](int a, int b) { return far_first ? key[a] > key[b] : key[a] < key[b]; });
  }
  // Blink test on raw 64-bit draws (cheaper than a real-valued draw per position).
  const auto blink_threshold = static_cast<uint64_t>(params_.blink_rate * 18446744073709551616.0);
  for (int u : removed) {
    double current_max = rs.max_length();
    int best_r = -1;
    int best_p = -1;
    double best_excess = std::numeric_limits<double>::infinity();
    double best_delta = std::numeric_limits<double>::infinity();
    for (int r = 0; r < rs.num_routes(); ++r) {
      const double len = rs.length(r);
      for (int p = 0; p <= rs.last_position(r); ++p) {
        if (rng() < blink_threshold) continue;
        const double delta = insertion_delta(rs, r, p, u);
        const double excess = std::max(0.0, len + delta - current_max);
        if (excess < best_excess || (excess == best_excess && delta < best_delta)) {
          best_excess = excess;
          best_delta = delta;
          best_r = r;
          best_p = p;
        }
      }
    }
    if (best_r < 0) {  // every position blinked: take the end of the shortest route
      best_r = 0;
      for (int r = 1; r < rs.num_routes(); ++r) {
        if (rs.length(r) < rs.length(best_r)) best_r = r;
      }
      best_p = rs.last_position(best_r);
    }
    rs.insert(u, best_r, best_p);
    const auto& seq = rs.sequence(best_r);
    touched.push_back(u);
    if (best_p >= 1) touched.push_back(seq[best_p]);
    if (best_p + 2 < static_cast<int>(seq.size())) touched.push_back(seq[best_p + 2]);
  }
}

void RuinRecreate::fill_empty_routes(RouteSet& rs, std::vector<int>& touched) const {
  if (!ctx_.nonempty_routes) return;
  const CostView& c = rs.cost();
  for (int r = 0; r < rs.num_routes(); ++r) {
    if (rs.last_position(r) >= 1) continue;
    int best = -1;
    double best_max = std::numeric_limits<double>::infinity();
    for (int x : ctx_.customers) {
      const int src = rs.route_of(x);
      if (src < 0 || src == r || rs.last_position(src) < 2) continue;
      const int i = rs.position_of(x);
      const int last = rs.last_position(src);
      const Segment rest[2] = {{src, 0, i - 1}, {src, i + 1, last}};
      const double src_len = rs.compose_length(src, rest, 2);
      const double new_len = c(rs.depot(r), x) + rs.closing_cost(r, x);
      const double m = std::max(src_len, new_len);
      if (m < best_max) {
        best_max = m;
        best = x;
      }
    }
    if (best < 0) return;  // not enough customers: the caller validated this cannot happen
    const auto& src = rs.sequence(rs.route_of(best));
    const int i = rs.position_of(best);
    if (i - 1 >= 1) touched.push_back(src[i - 1]);
    if (i + 1 < static_cast<int>(src.size())) touched.push_back(src[i + 1]);
    rs.remove(best);
    rs.insert(best, r, 0);
    touched.push_back(best);
  }
}

std::vector<int> RuinRecreate::apply(RouteSet& rs, Rng& rng) const {
  std::vector<int> touched;
  recreate(rs, ruin(rs, rng, touched), rng, touched);
  fill_empty_routes(rs, touched);
  return touched;
}

}  // namespace muitare::routing
