#include "server/link/agent_registry.hpp"

#include <utility>

namespace muitare::server {

AgentRecord& AgentRegistry::touch(AgentId agent, double now_s) {
  AgentRecord& r = agents_[agent];
  r.agent = agent;
  if (!r.online && r.heartbeats > 0) events_.push_back({AgentEventKind::kReturned, agent, r.session, now_s});
  r.online = true;
  r.last_heard_s = now_s;
  return r;
}

void AgentRegistry::on_heartbeat(AgentId agent, const protocol::Heartbeat& hb, double now_s) {
  const bool known = agents_.count(agent) != 0 && agents_[agent].heartbeats > 0;
  AgentRecord& r = touch(agent, now_s);
  if (!known) {
    events_.push_back({AgentEventKind::kJoined, agent, hb.session, now_s});
  } else if (hb.session != r.session) {
    events_.push_back({AgentEventKind::kRebooted, agent, hb.session, now_s});
    r.has_pose = false;
  } else {
    const uint8_t expected = static_cast<uint8_t>((r.last_counter + 1) & 0x0F);
    r.heartbeat_gaps += static_cast<uint8_t>((hb.counter - expected) & 0x0F);
  }
  r.session = hb.session;
  r.state = hb.state;
  r.error_flags = hb.error_flags;
  r.last_counter = hb.counter;
  ++r.heartbeats;
}

void AgentRegistry::on_pose(AgentId agent, const protocol::OdometryPose& pose, double now_s) {
  auto it = agents_.find(agent);
  if (it == agents_.end() || it->second.heartbeats == 0) return;  // unknown until its first heartbeat
  AgentRecord& r = touch(agent, now_s);
  r.has_pose = true;
  r.x = pose.x;
  r.y = pose.y;
  r.z = pose.z;
  r.yaw = pose.yaw;
}

void AgentRegistry::update(double now_s) {
  for (auto& [id, r] : agents_) {
    if (r.online && now_s - r.last_heard_s > timeout_s_) {
      r.online = false;
      events_.push_back({AgentEventKind::kLost, id, r.session, now_s});
    }
  }
}

std::vector<AgentEvent> AgentRegistry::take_events() { return std::exchange(events_, {}); }

const AgentRecord* AgentRegistry::find(AgentId agent) const {
  auto it = agents_.find(agent);
  return it == agents_.end() ? nullptr : &it->second;
}

}  // namespace muitare::server
