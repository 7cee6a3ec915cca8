// The factor graph G of the paper: nodes are segments, edges are merged inner connections with their
// relative transform. Segments joined by edges form sub-maps (union-find); per sub-map the transform of
// every member into the anchor's frame follows the spanning tree of edges from the anchor. An edge that
// closes a cycle must agree with the transforms already implied (checked by the caller with
// cycle_error()).
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <vector>

#include "server/mapping/segment_id.hpp"

namespace muitare::server::merge {

struct GraphEdge {
  SegmentId a, b;
  Eigen::Isometry3d T_Aa_Ab = Eigen::Isometry3d::Identity();
};

struct SubMapMembers {
  SegmentId anchor;  // lowest segment id of the group
  std::vector<std::pair<SegmentId, Eigen::Isometry3d>> T_M_A;  // includes the anchor (identity)
};

class SubmapGraph {
 public:
  void add_segment(SegmentId s);  // idempotent
  bool contains(SegmentId s) const;
  bool same_submap(SegmentId a, SegmentId b) const;
  // T_Aa_Ab implied by the current edges, if a and b are in one sub-map.
  std::optional<Eigen::Isometry3d> relative(SegmentId a, SegmentId b) const;
  void add_edge(const GraphEdge& e);  // adds both segments if unknown
  // Replaces the transform of the edge joining a and b (either direction; T given as b into a). False
  // when there is no such edge.
  bool update_edge(SegmentId a, SegmentId b, const Eigen::Isometry3d& T_Aa_Ab);
  SegmentId find(SegmentId s) const;  // union-find root
  std::vector<SubMapMembers> submaps() const;  // ascending by anchor
  const std::vector<GraphEdge>& edges() const { return edges_; }

 private:
  std::map<SegmentId, Eigen::Isometry3d> transforms_from_anchor(SegmentId anchor) const;
  mutable std::map<SegmentId, SegmentId> parent_;
  std::vector<GraphEdge> edges_;
};

// Disagreement of a proposed edge T_Aa_Ab with the sub-map's implied one: translation (m), rotation (rad).
struct CycleError {
  double translation_m = 0;
  double rotation_rad = 0;
};
CycleError cycle_error(const Eigen::Isometry3d& implied_T_Aa_Ab, const Eigen::Isometry3d& proposed_T_Aa_Ab);
// A and B agree: cycle_error(A, B) within t_m and r_rad (false when either holds NaN).
bool transforms_close(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B, double t_m, double r_rad);

}  // namespace muitare::server::merge
