#include "server/merge/submap_graph.hpp"

#include <algorithm>
#include <queue>

namespace muitare::server::merge {

void SubmapGraph::add_segment(SegmentId s) { parent_.try_emplace(s, s); }

bool SubmapGraph::contains(SegmentId s) const { return parent_.count(s) != 0; }

SegmentId SubmapGraph::find(SegmentId s) const {
  auto it = parent_.find(s);
  if (it == parent_.end()) return s;
  // Path halving.
  while (!(it->second == s)) {
    auto up = parent_.find(it->second);
    it->second = up->second;
    s = it->second;
    it = parent_.find(s);
  }
  return s;
}

bool SubmapGraph::same_submap(SegmentId a, SegmentId b) const {
  return contains(a) && contains(b) && find(a) == find(b);
}

void SubmapGraph::add_edge(const GraphEdge& e) {
  add_segment(e.a);
  add_segment(e.b);
  edges_.push_back(e);
  const SegmentId ra = find(e.a), rb = find(e.b);
  if (ra == rb) return;
  // The lower id becomes the root so the root is the anchor (lowest member).
  if (ra < rb) {
    parent_[rb] = ra;
  } else {
    parent_[ra] = rb;
  }
}

bool SubmapGraph::update_edge(SegmentId a, SegmentId b, const Eigen::Isometry3d& T_Aa_Ab) {
  for (auto& e : edges_) {
    if (e.a == a && e.b == b) {
      e.T_Aa_Ab = T_Aa_Ab;
      return true;
    }
    if (e.a == b && e.b == a) {
      e.T_Aa_Ab = T_Aa_Ab.inverse();
      return true;
    }
  }
  return false;
}

std::map<SegmentId, Eigen::Isometry3d> SubmapGraph::transforms_from_anchor(SegmentId anchor) const {
  std::map<SegmentId, Eigen::Isometry3d> T_M;
  T_M[anchor] = Eigen::Isometry3d::Identity();
  std::queue<SegmentId> q;
  q.push(anchor);
  while (!q.empty()) {
    const SegmentId u = q.front();
    q.pop();
    for (const auto& e : edges_) {
      if (e.a == u && !T_M.count(e.b)) {
        T_M[e.b] = T_M[u] * e.T_Aa_Ab;
        q.push(e.b);
      } else if (e.b == u && !T_M.count(e.a)) {
        T_M[e.a] = T_M[u] * e.T_Aa_Ab.inverse();
        q.push(e.a);
      }
    }
  }
  return T_M;
}

std::optional<Eigen::Isometry3d> SubmapGraph::relative(SegmentId a, SegmentId b) const {
  if (!same_submap(a, b)) return std::nullopt;
  const auto T_M = transforms_from_anchor(find(a));
  const auto ia = T_M.find(a), ib = T_M.find(b);
  if (ia == T_M.end() || ib == T_M.end()) return std::nullopt;
  return ia->second.inverse() * ib->second;
}

std::vector<SubMapMembers> SubmapGraph::submaps() const {
  std::map<SegmentId, SubMapMembers> groups;
  for (const auto& [s, p] : parent_) {
    const SegmentId root = find(s);
    groups[root].anchor = root;
  }
  std::vector<SubMapMembers> out;
  for (auto& [root, g] : groups) {
    const auto T_M = transforms_from_anchor(root);
    for (const auto& [s, T] : T_M) g.T_M_A.emplace_back(s, T);
    out.push_back(std::move(g));
  }
  return out;
}

CycleError cycle_error(const Eigen::Isometry3d& implied, const Eigen::Isometry3d& proposed) {
  const Eigen::Isometry3d D = implied.inverse() * proposed;
  CycleError e;
  e.translation_m = D.translation().norm();
  e.rotation_rad = Eigen::AngleAxisd(D.linear()).angle();
  return e;
}

bool transforms_close(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B, double t_m, double r_rad) {
  const CycleError e = cycle_error(A, B);
  return e.translation_m <= t_m && e.rotation_rad <= r_rad;
}

}  // namespace muitare::server::merge
