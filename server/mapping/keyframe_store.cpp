#include "server/mapping/keyframe_store.hpp"

#include <cmath>
#include <limits>
#include <queue>
#include <unordered_map>

namespace muitare::server {

const char* to_string(KeyframeVerdict v) {
  switch (v) {
    case KeyframeVerdict::kAccepted: return "accepted";
    case KeyframeVerdict::kEmpty: return "empty";
    case KeyframeVerdict::kNonFinitePose: return "non-finite pose";
    case KeyframeVerdict::kDuplicate: return "duplicate";
    case KeyframeVerdict::kOutOfOrder: return "out of order";
    case KeyframeVerdict::kBadAgent: return "bad agent";
  }
  return "unknown";
}

namespace {
bool rigid(const Eigen::Isometry3d& T) {
  if (!T.matrix().allFinite()) return false;
  const Eigen::Matrix3d R = T.linear();
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-3 && R.determinant() > 0;
}
}  // namespace

AddOutcome KeyframeStore::add(const Keyframe& kf) {
  AddOutcome out;
  out.segment = SegmentId{kf.agent, kf.session};
  if (kf.agent == 0) {
    out.verdict = KeyframeVerdict::kBadAgent;
    return out;
  }
  if (!rigid(kf.T_A_S) || !std::isfinite(kf.stamp_s)) {
    out.verdict = KeyframeVerdict::kNonFinitePose;
    return out;
  }
  const auto cur = current_session_.find(kf.agent);
  if (cur != current_session_.end() && kf.session < cur->second) {
    out.verdict = KeyframeVerdict::kOutOfOrder;
    return out;
  }
  auto seg_it = segments_.find(out.segment);
  if (seg_it != segments_.end() && !seg_it->second.keyframes.empty()) {
    const uint32_t last = seg_it->second.keyframes.back().id;
    if (kf.id == last) {
      out.verdict = KeyframeVerdict::kDuplicate;
      return out;
    }
    if (kf.id < last) {
      // An old id: a duplicate if stored, otherwise simply late.
      for (const auto& k : seg_it->second.keyframes) {
        if (k.id == kf.id) {
          out.verdict = KeyframeVerdict::kDuplicate;
          return out;
        }
      }
      out.verdict = KeyframeVerdict::kOutOfOrder;
      return out;
    }
  }
  StoredKeyframe stored;
  stored.id = kf.id;
  stored.stamp_s = kf.stamp_s;
  stored.T_A_S = kf.T_A_S;
  stored.points_S.reserve(kf.points_S.size());
  for (const auto& p : kf.points_S) {
    if (p.allFinite()) stored.points_S.push_back(p);
  }
  out.dropped_points = kf.points_S.size() - stored.points_S.size();
  if (stored.points_S.empty()) {
    out.verdict = KeyframeVerdict::kEmpty;
    return out;
  }
  if (seg_it == segments_.end()) {
    seg_it = segments_.emplace(out.segment, Segment{out.segment, {}}).first;
    out.new_segment = true;
  }
  auto& kfs = seg_it->second.keyframes;
  if (!kfs.empty()) {
    stored.path_length_m = kfs.back().path_length_m + (stored.position_A() - kfs.back().position_A()).norm();
  }
  kfs.push_back(std::move(stored));
  current_session_[kf.agent] = kf.session;
  out.index = kfs.size() - 1;
  ++keyframe_count_;
  return out;
}

const Segment* KeyframeStore::segment(SegmentId id) const {
  const auto it = segments_.find(id);
  return it == segments_.end() ? nullptr : &it->second;
}

std::vector<SegmentId> KeyframeStore::segment_ids() const {
  std::vector<SegmentId> ids;
  for (const auto& [id, s] : segments_) ids.push_back(id);
  return ids;
}

std::optional<SegmentId> KeyframeStore::current_segment(AgentId a) const {
  const auto it = current_session_.find(a);
  if (it == current_session_.end()) return std::nullopt;
  return SegmentId{a, it->second};
}

size_t nearest_keyframe(const Segment& segment, const Eigen::Vector3d& p_A) {
  size_t best = 0;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < segment.keyframes.size(); ++i) {
    const double d2 = (segment.keyframes[i].position_A() - p_A).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = i;
    }
  }
  return best;
}

std::vector<size_t> trajectory_path(const Segment& segment, size_t from, size_t to, double link_radius_m) {
  const auto& kfs = segment.keyframes;
  const size_t n = kfs.size();
  if (from >= n || to >= n) return {};
  if (from == to) return {from};
  // Spatial hash of keyframe positions (cell = link radius) for the proximity links.
  const double cell = std::max(link_radius_m, 1e-3);
  auto key = [cell](const Eigen::Vector3d& p) {
    const auto cx = static_cast<int64_t>(std::floor(p.x() / cell));
    const auto cy = static_cast<int64_t>(std::floor(p.y() / cell));
    return (cx << 32) ^ (cy & 0xffffffff);
  };
  std::unordered_map<int64_t, std::vector<size_t>> grid;
  for (size_t i = 0; i < n; ++i) grid[key(kfs[i].position_A())].push_back(i);

  const Eigen::Vector3d goal = kfs[to].position_A();
  std::vector<double> g(n, std::numeric_limits<double>::infinity());
  std::vector<size_t> parent(n, n);
  using Item = std::pair<double, size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  g[from] = 0;
  open.emplace((kfs[from].position_A() - goal).norm(), from);
  while (!open.empty()) {
    const auto [f, u] = open.top();
    open.pop();
    if (u == to) break;
    const Eigen::Vector3d pu = kfs[u].position_A();
    if (f - (pu - goal).norm() > g[u] + 1e-9) continue;  // stale entry
    auto relax = [&](size_t v) {
      const double c = g[u] + (kfs[v].position_A() - pu).norm();
      if (c < g[v]) {
        g[v] = c;
        parent[v] = u;
        open.emplace(c + (kfs[v].position_A() - goal).norm(), v);
      }
    };
    if (u > 0) relax(u - 1);
    if (u + 1 < n) relax(u + 1);
    const auto cx = static_cast<int64_t>(std::floor(pu.x() / cell));
    const auto cy = static_cast<int64_t>(std::floor(pu.y() / cell));
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        const auto it = grid.find(((cx + dx) << 32) ^ ((cy + dy) & 0xffffffff));
        if (it == grid.end()) continue;
        for (size_t v : it->second) {
          if (v != u && (kfs[v].position_A() - pu).norm() <= link_radius_m) relax(v);
        }
      }
    }
  }
  if (parent[to] == n) return {};
  std::vector<size_t> path;
  for (size_t v = to; v != from; v = parent[v]) path.push_back(v);
  path.push_back(from);
  return {path.rbegin(), path.rend()};
}

}  // namespace muitare::server
