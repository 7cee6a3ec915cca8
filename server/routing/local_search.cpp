#include "server/routing/local_search.hpp"

#include <algorithm>

namespace muitare::routing {
namespace {

constexpr int kMaxString = 3;

bool improves(double old_a, double old_b, double new_a, double new_b) {
  const double old_max = std::max(old_a, old_b);
  const double new_max = std::max(new_a, new_b);
  const double eps = 1e-9 * (1.0 + old_max);
  if (new_max < old_max - eps) return true;
  return new_max <= old_max && new_a + new_b < old_a + old_b - eps;
}

}  // namespace

void LocalSearch::activate(int node) {
  if (node < 0 || node >= static_cast<int>(queued_.size()) || queued_[node]) return;
  queued_[node] = 1;
  queue_.push_back(node);
}

// The ends of the re-joined segments are exactly the nodes whose predecessor or successor changes.
void LocalSearch::activate_ends(const RouteSet& rs, const Segment* s, int n) {
  for (int i = 0; i < n; ++i) {
    if (s[i].a > s[i].b) continue;
    const int first = rs.segment_first(s[i]);
    const int last = rs.segment_last(s[i]);
    if (rs.route_of(first) >= 0) activate(first);
    if (rs.route_of(last) >= 0) activate(last);
  }
}

bool LocalSearch::apply_if_better(RouteSet& rs, int ra, const Segment* sa, int na, int rb, const Segment* sb,
                                  int nb) {
  const double la = rs.compose_length(ra, sa, na);
  // Cheap rejection: route A alone already above the old pair maximum cannot improve.
  if (la > std::max(rs.length(ra), rs.length(rb))) return false;
  const double lb = rs.compose_length(rb, sb, nb);
  if (!improves(rs.length(ra), rs.length(rb), la, lb)) return false;
  auto qa = rs.compose_sequence(sa, na);
  auto qb = rs.compose_sequence(sb, nb);
  if (ctx_.nonempty_routes && (qa.size() < 2 || qb.size() < 2)) return false;
  activate_ends(rs, sa, na);
  activate_ends(rs, sb, nb);
  rs.set_sequence(ra, std::move(qa));
  rs.set_sequence(rb, std::move(qb));
  return true;
}

bool LocalSearch::apply_if_better(RouteSet& rs, int r, const Segment* s, int n) {
  const double l = rs.compose_length(r, s, n);
  if (!(l < rs.length(r) - 1e-9 * (1.0 + rs.length(r)))) return false;
  activate_ends(rs, s, n);
  rs.set_sequence(r, rs.compose_sequence(s, n));
  return true;
}

// Moves positions s..e of route ru to just after position p of route rv.
bool LocalSearch::try_relocate(RouteSet& rs, int ru, int s, int e, int rv, int p) {
  const int mu = rs.last_position(ru);
  if (s < 1 || e > mu || s > e) return false;
  if (ru != rv) {
    if (p < 0 || p > rs.last_position(rv)) return false;
    if (ctx_.nonempty_routes && s == 1 && e == mu) return false;
    const int mv = rs.last_position(rv);
    const Segment a[2] = {{ru, 0, s - 1}, {ru, e + 1, mu}};
    for (bool rev : {false, true}) {
      const Segment b[3] = {{rv, 0, p}, {ru, s, e, rev}, {rv, p + 1, mv}};
      if (apply_if_better(rs, ru, a, 2, rv, b, 3)) return true;
      if (s == e) break;
    }
    return false;
  }
  if (p >= s - 1 && p <= e) return false;
  if (p < 0 || p > mu) return false;
  for (bool rev : {false, true}) {
    if (p < s - 1) {
      const Segment q[4] = {{ru, 0, p}, {ru, s, e, rev}, {ru, p + 1, s - 1}, {ru, e + 1, mu}};
      if (apply_if_better(rs, ru, q, 4)) return true;
    } else {
      const Segment q[4] = {{ru, 0, s - 1}, {ru, e + 1, p}, {ru, s, e, rev}, {ru, p + 1, mu}};
      if (apply_if_better(rs, ru, q, 4)) return true;
    }
    if (s == e) break;
  }
  return false;
}

// Exchanges positions s1..e1 of route ru with positions s2..e2 of route rv (ru != rv).
bool LocalSearch::try_swap(RouteSet& rs, int ru, int s1, int e1, int rv, int s2, int e2) {
  const int mu = rs.last_position(ru);
  const int mv = rs.last_position(rv);
  if (s1 < 1 || e1 > mu || s1 > e1 || s2 < 1 || e2 > mv || s2 > e2) return false;
  const Segment a[3] = {{ru, 0, s1 - 1}, {rv, s2, e2}, {ru, e1 + 1, mu}};
  const Segment b[3] = {{rv, 0, s2 - 1}, {ru, s1, e1}, {rv, e2 + 1, mv}};
  return apply_if_better(rs, ru, a, 3, rv, b, 3);
}

// Reverses the part of route r between positions i and j so that seq[i] is followed by seq[j] (i < j).
bool LocalSearch::try_two_opt(RouteSet& rs, int r, int i, int j) {
  if (i >= j - 1) return false;
  const Segment q[3] = {{r, 0, i}, {r, i + 1, j, true}, {r, j + 1, rs.last_position(r)}};
  return apply_if_better(rs, r, q, 3);
}

// 2-opt*: after position i of route ru continue with route rv from position j (ru != rv); rv takes the
// old tail of ru. The reversed variant joins seq_u[i] to seq_v[j] and runs rv's head backwards.
bool LocalSearch::try_tail_exchange(RouteSet& rs, int ru, int i, int rv, int j) {
  const int mu = rs.last_position(ru);
  const int mv = rs.last_position(rv);
  if (i < 0 || i > mu || j < 1 || j > mv + 1) return false;
  {
    const Segment a[2] = {{ru, 0, i}, {rv, j, mv}};
    const Segment b[2] = {{rv, 0, j - 1}, {ru, i + 1, mu}};
    if (apply_if_better(rs, ru, a, 2, rv, b, 2)) return true;
  }
  if (j <= mv) {
    const Segment a[2] = {{ru, 0, i}, {rv, 1, j, true}};
    const Segment b[3] = {{rv, 0, 0}, {ru, i + 1, mu, true}, {rv, j + 1, mv}};
    if (apply_if_better(rs, ru, a, 2, rv, b, 3)) return true;
  }
  return false;
}

bool LocalSearch::try_node(RouteSet& rs, int u) {
  const auto& near = ctx_.near[u];
  const int limit = std::min<int>(ctx_.granularity, static_cast<int>(near.size()));
  for (int k = 0; k < limit; ++k) {
    const int v = near[k];
    const int ru = rs.route_of(u);
    const int rv = rs.route_of(v);
    if (ru < 0 || rv < 0) continue;
    const int i = rs.position_of(u);
    const int j = rs.position_of(v);
    // Relocate strings that start or end at u to just after v or just before v.
    for (int l = 1; l <= kMaxString; ++l) {
      if (try_relocate(rs, ru, i, i + l - 1, rv, j)) return true;
      if (try_relocate(rs, ru, i, i + l - 1, rv, j - 1)) return true;
      if (l > 1) {
        if (try_relocate(rs, ru, i - l + 1, i, rv, j)) return true;
        if (try_relocate(rs, ru, i - l + 1, i, rv, j - 1)) return true;
      }
    }
    if (ru == rv) {
      if (try_two_opt(rs, ru, std::min(i, j), std::max(i, j))) return true;
      continue;
    }
    // String exchanges that put u right after v, or right before v.
    for (int l1 = 1; l1 <= kMaxString; ++l1) {
      for (int l2 = 1; l2 <= kMaxString; ++l2) {
        if (try_swap(rs, ru, i, i + l1 - 1, rv, j + 1, j + l2)) return true;
        if (try_swap(rs, ru, i - l1 + 1, i, rv, j - l2, j - 1)) return true;
      }
    }
    if (try_tail_exchange(rs, ru, i, rv, j)) return true;
  }
  // Moves next to the depots: u at the start or end of every route, tails handed over whole.
  for (int r = 0; r < rs.num_routes(); ++r) {
    const int ru = rs.route_of(u);
    const int i = rs.position_of(u);
    for (int l = 1; l <= kMaxString; ++l) {
      if (try_relocate(rs, ru, i, i + l - 1, r, 0)) return true;
      if (try_relocate(rs, ru, i, i + l - 1, r, rs.last_position(r))) return true;
    }
    if (r != ru) {
      if (try_tail_exchange(rs, ru, i, r, 1)) return true;
      if (try_tail_exchange(rs, ru, i, r, rs.last_position(r) + 1)) return true;
    }
  }
  return false;
}

int LocalSearch::run(RouteSet& rs, Rng& rng, const Deadline& deadline, const std::vector<int>* start) {
  queued_.assign(ctx_.cost.n, 0);
  queue_.clear();
  head_ = 0;
  std::vector<int> first = start ? *start : ctx_.customers;
  std::shuffle(first.begin(), first.end(), rng);
  for (int u : first) {
    if (rs.route_of(u) >= 0) activate(u);
  }
  int moves = 0;
  for (size_t popped = 0; head_ < queue_.size(); ++popped) {
    if ((popped & 31) == 0 && deadline.passed()) break;
    const int u = queue_[head_++];
    queued_[u] = 0;
    if (head_ > 4096 && head_ * 2 > queue_.size()) {  // keep the queue compact
      queue_.erase(queue_.begin(), queue_.begin() + static_cast<long>(head_));
      head_ = 0;
    }
    if (try_node(rs, u)) {
      ++moves;
      activate(u);
    }
  }
  return moves;
}

}  // namespace muitare::routing
