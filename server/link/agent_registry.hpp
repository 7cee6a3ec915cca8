// Which agents are on the bus: join on the first heartbeat, a changed session id means the agent
// rebooted (new odometry origin A_i), silence past a timeout means lost. Time is passed in.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "server/mapping/keyframe.hpp"
#include "shared/protocol/messages.hpp"

namespace muitare::server {

enum class AgentEventKind { kJoined, kRebooted, kLost, kReturned };

struct AgentEvent {
  AgentEventKind kind = AgentEventKind::kJoined;
  AgentId agent = 0;
  uint16_t session = 0;
  double time_s = 0;
};

struct AgentRecord {
  AgentId agent = 0;
  uint16_t session = 0;
  protocol::AgentState state = protocol::AgentState::kBooting;
  uint8_t error_flags = 0;
  double last_heard_s = 0;
  bool online = false;
  uint32_t heartbeats = 0;
  uint32_t heartbeat_gaps = 0;  // heartbeats missed, from the 4-bit counter
  uint8_t last_counter = 0;
  // Latest cheap pose report (OdometryPose), in A_i.
  bool has_pose = false;
  double x = 0, y = 0, z = 0, yaw = 0;
};

class AgentRegistry {
 public:
  explicit AgentRegistry(double timeout_s) : timeout_s_(timeout_s) {}

  void on_heartbeat(AgentId agent, const protocol::Heartbeat& hb, double now_s);
  void on_pose(AgentId agent, const protocol::OdometryPose& pose, double now_s);
  // Marks agents silent for longer than the timeout as lost.
  void update(double now_s);

  std::vector<AgentEvent> take_events();
  const AgentRecord* find(AgentId agent) const;
  const std::map<AgentId, AgentRecord>& agents() const { return agents_; }

 private:
  AgentRecord& touch(AgentId agent, double now_s);

  double timeout_s_;
  std::map<AgentId, AgentRecord> agents_;
  std::vector<AgentEvent> events_;
};

}  // namespace muitare::server
