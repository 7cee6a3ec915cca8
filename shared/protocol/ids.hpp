// The 29-bit CAN identifier of every muitare frame, and the node and message-type numbers.
//
//   bit 28..26  priority      0 = most urgent (wins arbitration), 7 = least
//   bit 25..24  version       format version of the single-frame message (0 for ISO-TP frames)
//   bit 23..16  message type  MsgType below
//   bit 15..8   destination   node id (kBroadcast = every node)
//   bit  7..0   source        node id
//
// This is SAE J1939's layout (priority | EDP | DP | PF | PS | SA) with the two data-page bits used
// as a format version, so ISO-TP traffic (version 0, type 0xDA) is exactly ISO 15765-2 "normal fixed
// addressing": 0x18DA<dst><src> at priority 6, the identifiers Linux can-isotp and diagnostic tools
// expect. Carrying the version in the identifier keeps all 8 payload bytes of a classic frame for data
// and lets a DBC file (one layout per identifier) describe each version as its own message.
#pragma once

#include <cstdint>

namespace muitare::protocol {

using NodeId = uint8_t;

// --- Node ids -----------------------------------------------------------------------------------
inline constexpr NodeId kServerNode = 0;    // the exploration server
inline constexpr NodeId kFirstAgent = 1;    // agents are 1..kMaxAgents
inline constexpr NodeId kMaxAgents = 32;
// Each agent's drive controller is its own CAN node in hardware-in-loop runs: it takes VelocityCommand
// and publishes WheelOdometry / DriveStatus / Attitude (its board's IMU). Agent i's drive is node
// kDriveNodeBase + i (0x41..0x60).
inline constexpr NodeId kDriveNodeBase = 0x40;
inline constexpr NodeId kBroadcast = 0xFF;  // destination only: every node (e.g. an emergency stop)

constexpr bool is_agent(NodeId n) { return n >= kFirstAgent && n <= kMaxAgents; }
constexpr bool is_drive(NodeId n) { return n > kDriveNodeBase && n <= kDriveNodeBase + kMaxAgents; }
constexpr NodeId drive_node_of(NodeId agent) { return static_cast<NodeId>(kDriveNodeBase + agent); }
constexpr NodeId agent_of_drive(NodeId drive) { return static_cast<NodeId>(drive - kDriveNodeBase); }

// --- Priorities ---------------------------------------------------------------------------------
enum class Priority : uint8_t {
  kEmergency = 0,  // emergency stop
  kControl = 1,    // control commands, drive faults
  kDrive = 2,      // velocity commands and wheel odometry (closed loop, periodic)
  kStatus = 3,     // heartbeat, acknowledgements
  kOdometry = 4,   // pose reports
  kBulk = 6,       // ISO-TP transfers (ISO 15765-2's default priority for normal fixed addressing)
  kLowest = 7,
};

// --- Message types (the J1939 "PDU format" byte) ------------------------------------------------
enum class MsgType : uint8_t {
  // Single-frame messages, each described in messages.hpp and shared/protocol/muitare.dbc.
  kHeartbeat = 0x10,        // agent -> server, ~1 Hz
  kOdometryPose = 0x11,     // agent -> server, pose of the agent in its own frame A_i
  kAck = 0x12,              // any -> any, acknowledgement or error report
  kKeyframeAck = 0x13,      // server -> agent, which chunks of a keyframe it needs no more
  kPathEvent = 0x14,        // agent -> server, what became of a path (session 6: blocked)
  // 64-byte CAN FD frames of the keyframe stream (session 9, keyframe_stream.hpp), agent -> server.
  kKeyframeHead = 0x15,     // a keyframe's pose, stamp and frame count (its chunk 0)
  kKeyframeData = 0x16,     // up to 9 of its points (chunk 1..)
  kControlCommand = 0x20,   // server -> agent (or broadcast): start/stop/e-stop/return-home
  kVelocityCommand = 0x30,  // agent -> its drive
  kWheelOdometry = 0x31,    // drive -> its agent
  kDriveStatus = 0x32,      // drive -> its agent, state and fault flags
  kAttitude = 0x33,         // drive -> its agent, roll, pitch (gravity-referenced) and gyro yaw rate
  // ISO 15765-2 transport, normal fixed addressing. One type per addressing, both directions: the data
  // frames (SF/FF/CF) from A to B and the flow-control frames A sends for B's transfer to A all carry
  // 0x18DA<B><A>; the PCI type (first nibble) tells them apart, so a node runs one sender and one
  // receiver per peer at the same time (full duplex, as Linux can-isotp does).
  kIsoTpPhysical = 0xDA,    // point to point (SF, FF, CF, FC)
  kIsoTpFunctional = 0xDB,  // to kBroadcast, single frames only
};

// Format versions of the single-frame messages (the identifier's version field).
inline constexpr uint8_t kIsoTpIdVersion = 0;

// The identifier, field by field.
struct CanId {
  Priority priority = Priority::kLowest;
  uint8_t version = 0;  // 0..3
  MsgType type = MsgType::kHeartbeat;
  NodeId dst = 0;
  NodeId src = 0;
};

constexpr uint32_t make_id(Priority priority, uint8_t version, MsgType type, NodeId dst, NodeId src) {
  return (static_cast<uint32_t>(priority) & 0x7u) << 26 | (static_cast<uint32_t>(version) & 0x3u) << 24 |
         static_cast<uint32_t>(type) << 16 | static_cast<uint32_t>(dst) << 8 | static_cast<uint32_t>(src);
}
constexpr uint32_t make_id(const CanId& id) { return make_id(id.priority, id.version, id.type, id.dst, id.src); }

// Splits a 29-bit identifier (without CAN_EFF_FLAG). Every 29-bit value is a valid layout.
constexpr CanId parse_id(uint32_t id29) {
  CanId id;
  id.priority = static_cast<Priority>((id29 >> 26) & 0x7u);
  id.version = static_cast<uint8_t>((id29 >> 24) & 0x3u);
  id.type = static_cast<MsgType>((id29 >> 16) & 0xFFu);
  id.dst = static_cast<NodeId>((id29 >> 8) & 0xFFu);
  id.src = static_cast<NodeId>(id29 & 0xFFu);
  return id;
}

// ISO-TP identifiers: data and flow control from `src` to `dst`.
constexpr uint32_t isotp_id(NodeId dst, NodeId src) {
  return make_id(Priority::kBulk, kIsoTpIdVersion, MsgType::kIsoTpPhysical, dst, src);
}
static_assert(isotp_id(0x01, 0x00) == 0x18DA0100u, "normal fixed addressing, as ISO 15765-2");

}  // namespace muitare::protocol
