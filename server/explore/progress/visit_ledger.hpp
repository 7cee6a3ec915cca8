// The bookkeeping behind the completion rule (docs/explore.md, "session 5"): which viewpoints and cell anchors
// the planners chose for which agent and for which targets, which of them the agent has since visited, and how
// often each target was tried. A visit is judged on the scan that was taken there, not on the 10 Hz pose
// (which runs ahead of the map): a scan of the agent whose origin lies within visit_tolerance_m of the point,
// taken after the point was chosen. An agent that stands at the point sends no scan (the firmware makes a
// keyframe after 1 m / 20 degrees of motion), so standing at the point for scan_wait_s also counts, with what
// the map already holds from its last scan (counted apart).
//
// Pure bookkeeping: positions in the planner's frame, targets as keys; no world model, no planning.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <tuple>
#include <vector>

#include "server/explore/plan_result.hpp"

namespace muitare::explore {

// A target of the exploration: an uncovered surface voxel (its id in the world model) or a ground frontier
// (WorldModel::frontier_key). Ordered, so sets of them are sorted vectors.
struct TargetRef {
  bool frontier = false;
  uint64_t key = 0;  // voxel id or frontier key
  bool operator==(const TargetRef&) const = default;
  auto operator<=>(const TargetRef&) const = default;
};

struct VisitLedgerConfig {
  double tolerance_m = 1.5;    // horizontal distance of a scan's ground point to the visited point
  double tolerance_z_m = 1.0;  // ... and in height (the same floor)
  double scan_wait_s = 4.0;    // standing this long within tolerance without a scan counts as a visit
  double record_ttl_s = 60.0;  // a point not chosen again for this long and never visited is forgotten
};

class VisitLedger {
 public:
  explicit VisitLedger(const VisitLedgerConfig& config = {}) : config_(config) {}

  // The planner chose a viewpoint at ground point p for `agent`, to resolve these targets (sorted or not).
  // Chosen again (same point, 0.5 m grid): its targets are merged and it lives on.
  void choose_viewpoint(AgentId agent, const Eigen::Vector3f& p, const std::vector<TargetRef>& targets, double now_s);
  // The global planner routed `cell` to `agent` with its anchor at ground point p.
  void choose_anchor(AgentId agent, const Eigen::Vector3f& p, uint64_t cell, double now_s);
  // A scan of `agent` with its sensor on ground point p (integrated into the map before the next judge()).
  void add_scan(AgentId agent, const Eigen::Vector3f& ground_p);

  struct Judged {
    std::vector<TargetRef> tried;  // targets of visited viewpoints (each once per visit): count an attempt
    struct Cell {
      AgentId agent = 0;
      uint64_t cell = 0;
      Eigen::Vector3f anchor = Eigen::Vector3f::Zero();
    };
    std::vector<Cell> cells;       // cell anchors visited
    int by_scan = 0, standing = 0; // how the visits were established
  };
  // Judge the visits since the last call: the scans added since, and agents standing at a point for
  // scan_wait_s (positions: the agents' current ground points). Visited points are forgotten; stale ones too.
  Judged judge(double now_s, const std::map<AgentId, Eigen::Vector3f>& agent_ground);

  // Points an agent stands at (within tolerance) that still wait for their scan: completion must wait.
  int pending(const std::map<AgentId, Eigen::Vector3f>& agent_ground) const;

  // Whether `agent` has an unvisited viewpoint within tolerance of p with a target not yet resolved.
  template <class Resolved>
  bool live_viewpoint(AgentId agent, const Eigen::Vector3f& p, Resolved&& resolved) const {
    for (const auto& [key, r] : records_) {
      if (r.anchor || r.agent != agent || !near(r, p)) continue;
      for (const TargetRef& t : r.targets)
        if (!resolved(t)) return true;
    }
    return false;
  }

  // One attempt more at a target; returns the count so far.
  int count_attempt(const TargetRef& t) { return ++attempts_[t]; }
  int attempts(const TargetRef& t) const;
  // A visited cell the planner found nothing to do in (SubmapPlanner): settled at this anchor.
  void settle(uint64_t cell, const Eigen::Vector3f& anchor) { visited_cells_[cell] = anchor; }
  // Settled cells (the planner may give up what is left in them once every agent is idle).
  bool cell_visited(uint64_t cell) const { return visited_cells_.count(cell) != 0; }
  // ... at an anchor within tolerance of p (the anchor has not moved since: the map did not grow towards it).
  bool cell_visited_at(uint64_t cell, const Eigen::Vector3f& p) const {
    auto it = visited_cells_.find(cell);
    return it != visited_cells_.end() && near_point(it->second, p);
  }
  const std::map<uint64_t, Eigen::Vector3f>& visited_cells() const { return visited_cells_; }

 private:
  struct Record {
    AgentId agent = 0;
    Eigen::Vector3f p = Eigen::Vector3f::Zero();
    bool anchor = false;
    uint64_t cell = 0;                // anchors
    std::vector<TargetRef> targets;   // viewpoints (sorted, unique)
    double chosen_s = 0;              // last chosen
    double standing_since_s = -1;     // agent within tolerance since (-1: not)
  };
  bool near(const Record& r, const Eigen::Vector3f& p) const { return near_point(r.p, p); }
  bool near_point(const Eigen::Vector3f& a, const Eigen::Vector3f& p) const;
  // A viewpoint by its point on a 0.5 m grid, an anchor by its cell (its point may move between plans).
  using Key = std::tuple<AgentId, bool, uint64_t>;

  VisitLedgerConfig config_;
  std::map<Key, Record> records_;  // deterministic order
  std::vector<std::pair<AgentId, Eigen::Vector3f>> scans_;  // since the last judge()
  std::map<TargetRef, int> attempts_;
  std::map<uint64_t, Eigen::Vector3f> visited_cells_;  // cell -> the anchor it was last visited at
};

}  // namespace muitare::explore
