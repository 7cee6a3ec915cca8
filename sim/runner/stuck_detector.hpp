// Which agents make no progress: an agent that has not moved more than `radius_m` from where it was
// for `after_s` simulated seconds, while nobody told it to stop, is stuck. A pure core: true
// positions, "told to stop" and time in, states out (no clock, no I/O), so it is tested on its own.
//
// Why displacement and not the explored volume: the explored volume is the team's, and one agent can
// sit walled in or pushing against a wall while the others still explore; displacement is what each
// agent itself does. An agent told to stop (the server's "stop here": it is done) is not stuck however
// long it stands. An agent that moves again leaves the stuck state (the time it spent stuck is kept).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace muitare::sim {

struct StuckConfig {
  double after_s = 120;   // no displacement beyond radius_m for this long -> stuck
  double radius_m = 1.0;
};

enum class AgentProgress { kMoving, kDone, kStuck };
const char* to_string(AgentProgress p);

struct AgentProgressState {
  AgentProgress state = AgentProgress::kMoving;
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero();  // where the current still period began
  double anchor_time_s = 0;
  double stuck_since_s = -1;   // the start of the current stuck period (anchor time), -1 when not stuck
  double stuck_total_s = 0;    // over every stuck period so far (the current one up to the last update)
  int stuck_periods = 0;
  bool started = false;
};

class StuckDetector {
 public:
  StuckDetector(int agents, const StuckConfig& config);

  // Call with increasing time; positions in any fixed frame (the simulator's world frame).
  void update(int agent, double t_s, const Eigen::Vector3d& position, bool told_to_stop);
  // An agent that restarted (reboot) is given a fresh still period from now.
  void restart(int agent, double t_s, const Eigen::Vector3d& position);

  const AgentProgressState& state(int agent) const { return states_[static_cast<size_t>(agent)]; }
  int agents() const { return static_cast<int>(states_.size()); }
  bool any_stuck() const;
  bool all_stuck_or_done() const;

 private:
  StuckConfig config_;
  std::vector<AgentProgressState> states_;
  std::vector<double> last_t_;
};

}  // namespace muitare::sim
