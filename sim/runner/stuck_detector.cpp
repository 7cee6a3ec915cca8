#include "sim/runner/stuck_detector.hpp"

#include <stdexcept>

namespace muitare::sim {

const char* to_string(AgentProgress p) {
  switch (p) {
    case AgentProgress::kMoving: return "moving";
    case AgentProgress::kDone: return "done";
    case AgentProgress::kStuck: return "stuck";
  }
  return "?";
}

namespace {
size_t checked_count(int agents, const StuckConfig& config) {
  if (agents < 0 || !(config.after_s > 0) || !(config.radius_m > 0))
    throw std::invalid_argument("stuck detection needs agents >= 0, after_s > 0 and radius_m > 0");
  return static_cast<size_t>(agents);
}
}  // namespace

StuckDetector::StuckDetector(int agents, const StuckConfig& config)
    : config_(config), states_(checked_count(agents, config)), last_t_(states_.size(), 0) {}

void StuckDetector::restart(int agent, double t_s, const Eigen::Vector3d& position) {
  AgentProgressState& s = states_.at(static_cast<size_t>(agent));
  if (s.state == AgentProgress::kStuck) s.stuck_since_s = -1;
  s.state = AgentProgress::kMoving;
  s.anchor = position;
  s.anchor_time_s = t_s;
  s.started = true;
  last_t_[static_cast<size_t>(agent)] = t_s;
}

void StuckDetector::update(int agent, double t_s, const Eigen::Vector3d& position, bool told_to_stop) {
  AgentProgressState& s = states_.at(static_cast<size_t>(agent));
  const double dt = s.started ? t_s - last_t_[static_cast<size_t>(agent)] : 0;
  last_t_[static_cast<size_t>(agent)] = t_s;
  if (!s.started) {
    restart(agent, t_s, position);
    return;
  }
  const bool moved = (position - s.anchor).norm() > config_.radius_m;
  if (moved || told_to_stop) {
    s.anchor = position;  // a new still period begins here
    s.anchor_time_s = t_s;
  }
  if (told_to_stop) {
    if (s.state == AgentProgress::kStuck) s.stuck_since_s = -1;
    s.state = AgentProgress::kDone;
    return;
  }
  if (s.state == AgentProgress::kStuck) {
    if (moved) {
      s.state = AgentProgress::kMoving;
      s.stuck_since_s = -1;
    } else {
      s.stuck_total_s += dt;
    }
    return;
  }
  s.state = AgentProgress::kMoving;
  if (t_s - s.anchor_time_s >= config_.after_s) {
    s.state = AgentProgress::kStuck;
    s.stuck_since_s = s.anchor_time_s;
    s.stuck_total_s += t_s - s.anchor_time_s;
    ++s.stuck_periods;
  }
}

bool StuckDetector::any_stuck() const {
  for (const auto& s : states_)
    if (s.state == AgentProgress::kStuck) return true;
  return false;
}

bool StuckDetector::all_stuck_or_done() const {
  for (const auto& s : states_)
    if (s.state == AgentProgress::kMoving) return false;
  return !states_.empty();
}

}  // namespace muitare::sim
