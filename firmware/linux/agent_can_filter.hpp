// The acceptance filters of muitare-agent's bus port (--can-filter on): the only frames the agent acts on.
//
// Matched on the identifier's destination and source fields (shared/protocol/ids.hpp's layout), extended
// frames only; every priority, version and message type passes:
//   server -> this agent, server -> every node (kBroadcast), this agent's drive (0x40+N) -> this agent.
// On SocketCAN the kernel drops everything else before it reaches the process (the other agents' keyframe
// streams and drives: in the QEMU VM that was most of an agent's CPU, docs/hil.md "Session 8").
#pragma once

#include "shared/bus/port_options.hpp"
#include "shared/protocol/ids.hpp"

namespace muitare::firmware::linux_agent {

// The identifier with only its destination and source fields set (priority, version and type zero): as a
// filter id, and with dst = src = 0xFF as the mask that compares those two fields alone.
constexpr canid_t addressed_id(protocol::NodeId dst, protocol::NodeId src) {
  return static_cast<canid_t>(protocol::make_id(static_cast<protocol::Priority>(0), 0, static_cast<protocol::MsgType>(0), dst, src));
}
inline constexpr canid_t kDstSrcMask = addressed_id(0xFF, 0xFF) | CAN_EFF_FLAG;
static_assert(kDstSrcMask == (0xFFFFu | CAN_EFF_FLAG), "destination and source are the identifier's low 16 bits");

// Adds the agent's three filters; false when the options have no room left for them (none added then).
inline bool add_agent_can_filters(bus::PortOptions& options, protocol::NodeId node) {
  if (static_cast<size_t>(options.filter_count) + 3 > bus::PortOptions::kMaxFilters) return false;
  options.add_filter(CAN_EFF_FLAG | addressed_id(node, protocol::kServerNode), kDstSrcMask);
  options.add_filter(CAN_EFF_FLAG | addressed_id(protocol::kBroadcast, protocol::kServerNode), kDstSrcMask);
  options.add_filter(CAN_EFF_FLAG | addressed_id(node, protocol::drive_node_of(node)), kDstSrcMask);
  return true;
}

}  // namespace muitare::firmware::linux_agent
