// The Drive port on a real robot: each command becomes the protocol's VelocityCommand to the agent's
// drive controller node (protocol::drive_node_of(agent)), with a sequence number and a command
// timeout so the drive stops by itself if the agent goes quiet. Try-once sends: a full bus queue
// drops the command (counted); the next control period sends a fresh one.
#pragma once

#include <cstdint>

#include "firmware/core/ports.hpp"
#include "shared/can/can_port.hpp"
#include "shared/protocol/ids.hpp"
#include "shared/protocol/messages.hpp"

namespace muitare::firmware {

class CanDrive : public Drive {
 public:
  // timeout_ms: the drive's own watchdog on our commands (travels in 10 ms steps).
  CanDrive(can::Port& port, uint8_t agent_node, uint16_t timeout_ms = 100)
      : port_(port), agent_(agent_node), timeout_ms_(timeout_ms) {}

  void command(float forward_mps, float yaw_rate_rps) override {
    protocol::VelocityCommand m;
    m.forward_mps = forward_mps;
    m.yaw_rate_rps = yaw_rate_rps;
    m.seq = seq_++;
    m.timeout_ms = timeout_ms_;
    m.hold = forward_mps == 0.0f && yaw_rate_rps == 0.0f;
    if (port_.send(protocol::encode(m, agent_, protocol::drive_node_of(agent_)), 0) == can::SendResult::kSent)
      ++sent_;
    else
      ++dropped_;
  }
  uint32_t sent() const { return sent_; }
  uint32_t dropped() const { return dropped_; }

 private:
  can::Port& port_;
  uint8_t agent_;
  uint16_t timeout_ms_;
  uint16_t seq_ = 0;
  uint32_t sent_ = 0, dropped_ = 0;
};

}  // namespace muitare::firmware
