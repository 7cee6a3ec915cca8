#include "server/explore/progress/visit_ledger.hpp"

#include <algorithm>
#include <cmath>

#include "server/explore/world/voxel_key.hpp"

namespace muitare::explore {

namespace {
constexpr float kViewpointGridM = 0.5f;
}

bool VisitLedger::near_point(const Eigen::Vector3f& a, const Eigen::Vector3f& p) const {
  const float dx = p.x() - a.x(), dy = p.y() - a.y();
  return dx * dx + dy * dy <= static_cast<float>(config_.tolerance_m * config_.tolerance_m) &&
         std::abs(p.z() - a.z()) <= static_cast<float>(config_.tolerance_z_m);
}

void VisitLedger::choose_viewpoint(AgentId agent, const Eigen::Vector3f& p, const std::vector<TargetRef>& targets,
                                   double now_s) {
  if (!p.allFinite() || targets.empty()) return;
  const Index3 q{static_cast<int>(std::floor(p.x() / kViewpointGridM)), static_cast<int>(std::floor(p.y() / kViewpointGridM)),
                 static_cast<int>(std::floor(p.z() / kViewpointGridM))};
  if (!index_in_range(q)) return;
  Record& r = records_[Key{agent, false, pack_key(q)}];
  if (r.targets.empty()) {
    r.agent = agent;
    r.p = p;
  }
  r.chosen_s = now_s;
  r.targets.insert(r.targets.end(), targets.begin(), targets.end());
  std::sort(r.targets.begin(), r.targets.end());
  r.targets.erase(std::unique(r.targets.begin(), r.targets.end()), r.targets.end());
}

void VisitLedger::choose_anchor(AgentId agent, const Eigen::Vector3f& p, uint64_t cell, double now_s) {
  if (!p.allFinite()) return;
  Record& r = records_[Key{agent, true, cell}];
  if (!r.anchor || (r.p - p).norm() > static_cast<float>(config_.tolerance_m)) r.standing_since_s = -1;
  r.agent = agent;
  r.anchor = true;
  r.cell = cell;
  r.p = p;
  r.chosen_s = now_s;
}

void VisitLedger::add_scan(AgentId agent, const Eigen::Vector3f& ground_p) {
  if (ground_p.allFinite()) scans_.emplace_back(agent, ground_p);
}

VisitLedger::Judged VisitLedger::judge(double now_s, const std::map<AgentId, Eigen::Vector3f>& agent_ground) {
  Judged out;
  for (auto it = records_.begin(); it != records_.end();) {
    Record& r = it->second;
    bool visited = false;
    for (const auto& [agent, p] : scans_) {
      if (agent == r.agent && near(r, p)) {
        visited = true;
        ++out.by_scan;
        break;
      }
    }
    if (!visited) {
      auto a = agent_ground.find(r.agent);
      const bool there = a != agent_ground.end() && near(r, a->second);
      if (!there) {
        r.standing_since_s = -1;
      } else if (r.standing_since_s < 0) {
        r.standing_since_s = now_s;
      } else if (now_s - r.standing_since_s >= config_.scan_wait_s) {
        visited = true;
        ++out.standing;
      }
    }
    if (visited) {
      if (r.anchor) {
        out.cells.push_back({r.agent, r.cell, r.p});
      } else {
        out.tried.insert(out.tried.end(), r.targets.begin(), r.targets.end());
      }
      it = records_.erase(it);
    } else if (now_s - r.chosen_s > config_.record_ttl_s) {
      it = records_.erase(it);
    } else {
      ++it;
    }
  }
  scans_.clear();
  // A target chosen at two points visited at once is tried once.
  std::sort(out.tried.begin(), out.tried.end());
  out.tried.erase(std::unique(out.tried.begin(), out.tried.end()), out.tried.end());
  return out;
}

int VisitLedger::pending(const std::map<AgentId, Eigen::Vector3f>& agent_ground) const {
  int n = 0;
  for (const auto& [key, r] : records_) {
    auto a = agent_ground.find(r.agent);
    if (a != agent_ground.end() && near(r, a->second)) ++n;
  }
  return n;
}

int VisitLedger::attempts(const TargetRef& t) const {
  auto it = attempts_.find(t);
  return it == attempts_.end() ? 0 : it->second;
}

}  // namespace muitare::explore
