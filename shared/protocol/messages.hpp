// The single-frame messages: one plain struct each, with units and frames in the comments.
//
// Every message is exactly 8 payload bytes, so it goes in a classic CAN frame and therefore also on a
// CAN FD bus (FD controllers accept classic frames). Fields are little-endian ("Intel" in DBC terms),
// bit-packed where noted; bit numbers count from bit 0 of byte 0. shared/protocol/muitare.dbc describes
// the same layouts (tests/shared/protocol checks it with canmatrix).
//
// Version: each struct's kVersion goes in the identifier's version field (ids.hpp). decode() rejects a
// frame whose type is not the struct's (kUnsupported), whose version is not kVersion (kBadVersion) or
// whose length, reserved bits or enum values are wrong (kMalformed). Priorities: kPriority, except that
// an emergency stop ControlCommand goes out at Priority::kEmergency.
//
// encode() rounds to the wire resolution and saturates values outside the wire range (NaN encodes as 0);
// fits() says whether a message is representable without saturation.
#pragma once

#include <cstddef>
#include <cstdint>

#include "shared/can/can_frame.hpp"
#include "shared/core/status.hpp"
#include "shared/protocol/ids.hpp"

namespace muitare::protocol {

inline constexpr uint8_t kMessageBytes = 8;

// ------------------------------------------------------------------------------------------------
// Heartbeat, agent -> server (dst kServerNode), about 1 Hz.
//   byte 0 bits 0..3  state            AgentState
//   byte 0 bits 4..7  counter          0..15, +1 per heartbeat (lost heartbeats show as gaps)
//   byte 1            error_flags      HeartbeatError bits, latched since the previous heartbeat
//   bytes 2..3        session          boot id: the agent picks a new nonzero value at every boot, so a
//                                      changed session tells the server "new odometry origin A_i"
//   bytes 4..6        uptime_ms        agent clock, milliseconds, modulo 2^24 (wraps after 4.66 h)
//   byte 7            keyframes_sent   keyframes fully sent this session, modulo 256
enum class AgentState : uint8_t {
  kBooting = 0,
  kIdle = 1,           // waiting for kStart
  kExploring = 2,      // following paths
  kReturningHome = 3,
  kStopped = 4,        // kStop received, holding still
  kEmergencyStop = 5,  // latched until kClearEmergencyStop
  kFault = 6,          // cannot continue (see error_flags)
  kHome = 7,           // returned to its start pose
};
inline constexpr uint8_t kAgentStateCount = 8;

enum HeartbeatError : uint8_t {
  kErrLidar = 1u << 0,        // no or bad lidar scans
  kErrDrive = 1u << 1,        // drive reported a fault or stopped answering
  kErrCanTx = 1u << 2,        // CAN frames refused by the controller (tx overflow)
  kErrIsoTp = 1u << 3,        // an ISO-TP transfer failed
  kErrOdometry = 1u << 4,     // odometry degraded (e.g. wheel slip, scan matching failed)
  kErrBattery = 1u << 5,      // battery low
  kErrMemory = 1u << 6,       // a fixed pool or queue was exhausted
  kErrPathRejected = 1u << 7, // a path from the server failed to decode or was stale
};

struct Heartbeat {
  static constexpr MsgType kType = MsgType::kHeartbeat;
  static constexpr uint8_t kVersion = 1;
  static constexpr Priority kPriority = Priority::kStatus;
  AgentState state = AgentState::kBooting;
  uint8_t counter = 0;         // 0..15
  uint8_t error_flags = 0;     // HeartbeatError bits
  uint16_t session = 0;        // boot id, nonzero
  uint32_t uptime_ms = 0;      // agent clock, ms; only the low 24 bits travel
  uint8_t keyframes_sent = 0;  // modulo 256
};

// ------------------------------------------------------------------------------------------------
// OdometryPose, agent -> server: the agent's pose in its own odometry frame A_i (origin = its start
// pose; x forward, y left, z up at start). 10 Hz or so. Bit-packed:
//   bits  0..15  x        int16, 0.01 m   (range +-327.67 m)
//   bits 16..31  y        int16, 0.01 m
//   bits 32..43  yaw      uint12, 2*pi/4096 rad (0.088 deg), yaw wrapped into [0, 2*pi)
//   bits 44..51  z        int8, 0.1 m     (range +-12.7 m)
//   bits 52..63  stamp    uint12, agent clock in ms modulo 4096; unwrap_stamp_ms() recovers the full
//                         time against any reference within +-2 s (e.g. the reception time mapped
//                         through the heartbeat's uptime).
// Keyframes carry the exact pose (float32); this message is the cheap "where is it now".
struct OdometryPose {
  static constexpr MsgType kType = MsgType::kOdometryPose;
  static constexpr uint8_t kVersion = 1;
  static constexpr Priority kPriority = Priority::kOdometry;
  float x = 0, y = 0, z = 0;  // metres, frame A_i
  float yaw = 0;              // radians, counter-clockwise about z of A_i; decodes into [0, 2*pi)
  uint32_t stamp_ms = 0;      // agent clock, ms; decodes as stamp modulo 4096
};
inline constexpr uint32_t kOdometryStampModulo = 4096;
// The value congruent to `stamp_mod` (mod 4096) nearest to `reference_ms`.
uint32_t unwrap_stamp_ms(uint32_t stamp_mod, uint32_t reference_ms);

// ------------------------------------------------------------------------------------------------
// Ack, any -> any: acknowledges a command or reports an error.
//   byte 0      acked_type  MsgType of what is acknowledged (kIsoTpPhysical for an ISO-TP payload)
//   byte 1      code        a muitare::Status value: kOk = accepted, anything else = why not
//   bytes 2..3  seq         the acknowledged message's sequence number (ControlCommand::seq,
//                           Path sequence, ...); 0 when it has none
//   bytes 4..7  detail      uint32, message-specific (e.g. keyframe id, error count)
struct Ack {
  static constexpr MsgType kType = MsgType::kAck;
  static constexpr uint8_t kVersion = 1;
  static constexpr Priority kPriority = Priority::kStatus;
  MsgType acked_type = MsgType::kControlCommand;
  Status code = Status::kOk;
  uint16_t seq = 0;
  uint32_t detail = 0;
};

// ------------------------------------------------------------------------------------------------
// KeyframeAck, server -> agent (session 5): which chunks of one keyframe the server needs no more, so
// the agent re-sends only the missing ones (docs/faults.md). The server sends one after every keyframe
// chunk it receives (duplicates and late ones included), for the 8-chunk window that chunk is in; a
// bit stays set once set (the server holds that chunk, or it already delivered the keyframe and wants
// nothing more of it). Cumulative, so a lost KeyframeAck is repaired by the next one.
//   bits  0..15  session      the agent session the keyframe belongs to (nonzero)
//   bits 16..47  keyframe_id  uint32, as in the chunk header
//   bits 48..55  done         bit i set: chunk 8 * window + i is not needed (held, or keyframe delivered)
//   bits 56..60  window       0..31: chunks 8 * window .. 8 * window + 7 (256 chunks at most)
//   bits 61..63  reserved, 0 (else kMalformed)
struct KeyframeAck {
  static constexpr MsgType kType = MsgType::kKeyframeAck;
  static constexpr uint8_t kVersion = 1;
  static constexpr Priority kPriority = Priority::kStatus;
  uint16_t session = 0;
  uint32_t keyframe_id = 0;
  uint8_t done = 0;    // bitmap over the window's 8 chunks
  uint8_t window = 0;  // 0..kKeyframeAckWindows-1
};
inline constexpr unsigned kKeyframeAckWindowChunks = 8;
inline constexpr unsigned kKeyframeAckWindows = 32;

// ------------------------------------------------------------------------------------------------
// PathEvent, agent -> server (session 6): what became of a path the agent had accepted. kBlocked: the
// agent's safety layer could not get along it (an obstacle in its corridor, or the drive stalled) after
// its back-offs, so it dropped the path and stands still; the planner should plan around where it is.
//   bits  0..31  sequence  the path's sequence number (Path::sequence, as in its Ack's detail)
//   bits 32..35  event     PathEventKind (1..; other values kMalformed)
//   bits 36..39  reasons   PathEventReason bits (what stopped it)
//   bits 40..47  backoffs  back-offs the agent made before giving up (saturates at 255)
//   bits 48..63  session   the agent session the path was planned for (nonzero)
enum class PathEventKind : uint8_t {
  kBlocked = 1,
};
enum PathEventReason : uint8_t { kReasonObstacle = 1u << 0, kReasonStall = 1u << 1 };

struct PathEvent {
  static constexpr MsgType kType = MsgType::kPathEvent;
  static constexpr uint8_t kVersion = 1;
  static constexpr Priority kPriority = Priority::kStatus;
  uint32_t sequence = 0;
  PathEventKind event = PathEventKind::kBlocked;
  uint8_t reasons = 0;   // PathEventReason bits, 4 bits on the wire
  uint8_t backoffs = 0;
  uint16_t session = 0;  // nonzero
};

// ------------------------------------------------------------------------------------------------
// ControlCommand, server -> agent (or kBroadcast). The agent answers with an Ack carrying seq.
//   byte 0      command   Command
//   byte 1      reserved  0
//   bytes 2..3  session   the agent session this is meant for; 0 = whatever session (an agent that
//                         rebooted ignores commands for its previous session, answering kStale)
//   bytes 4..5  seq       uint16, +1 per command from the server
//   bytes 6..7  reserved  0
enum class Command : uint8_t {
  kStart = 1,               // begin exploring (follow paths)
  kStop = 2,                // controlled stop, hold position
  kEmergencyStop = 3,       // stop now (sent at Priority::kEmergency), latched
  kReturnHome = 4,          // drive back to the start pose
  kClearEmergencyStop = 5,  // release the latch; the agent goes to kStopped
};

struct ControlCommand {
  static constexpr MsgType kType = MsgType::kControlCommand;
  static constexpr uint8_t kVersion = 1;
  static constexpr Priority kPriority = Priority::kControl;
  Command command = Command::kStop;
  uint16_t session = 0;
  uint16_t seq = 0;
};

// ------------------------------------------------------------------------------------------------
// VelocityCommand, agent -> its drive (drive_node_of(agent)), at the control rate (e.g. 50 Hz).
//   bytes 0..1  forward     int16, 0.001 m/s   along x of the base frame
//   bytes 2..3  yaw_rate    int16, 0.001 rad/s counter-clockwise about z of the base frame
//   bytes 4..5  seq         uint16, +1 per command
//   byte 6      timeout     uint8, 10 ms: the drive stops if no newer command comes in this time
//                           (0 = the drive's own default)
//   byte 7      flags       bit 0: hold (brake, ignore the speeds); bits 1..7 reserved 0
struct VelocityCommand {
  static constexpr MsgType kType = MsgType::kVelocityCommand;
  static constexpr uint8_t kVersion = 1;
  static constexpr Priority kPriority = Priority::kDrive;
  float forward_mps = 0;     // m/s
  float yaw_rate_rps = 0;    // rad/s
  uint16_t seq = 0;
  uint16_t timeout_ms = 0;   // travels in 10 ms steps, 0..2550
  bool hold = false;
};

// ------------------------------------------------------------------------------------------------
// WheelOdometry, drive -> its agent, at the drive's rate (e.g. 50 Hz): the measured base velocity.
//   bytes 0..1  forward     int16, 0.001 m/s
//   bytes 2..3  yaw_rate    int16, 0.001 rad/s
//   bytes 4..5  stamp_ms    uint16, drive clock in ms modulo 65536 (integrate over stamp differences,
//                           so a lost frame costs accuracy, not time)
//   byte 6      seq         uint8, +1 per frame
//   byte 7      flags       bit 0: stalled (commanded but not moving), bit 1: slip suspected
struct WheelOdometry {
  static constexpr MsgType kType = MsgType::kWheelOdometry;
  static constexpr uint8_t kVersion = 1;
  static constexpr Priority kPriority = Priority::kDrive;
  float forward_mps = 0;
  float yaw_rate_rps = 0;
  uint16_t stamp_ms = 0;
  uint8_t seq = 0;
  uint8_t flags = 0;
};
enum WheelOdometryFlag : uint8_t { kWheelStalled = 1u << 0, kWheelSlip = 1u << 1 };

// ------------------------------------------------------------------------------------------------
// DriveStatus, drive -> its agent, about 10 Hz and at once on any change of state or faults.
//   byte 0      state         DriveState
//   byte 1      reserved      0
//   bytes 2..3  fault_flags   DriveFault bits (current faults)
//   bytes 4..5  last_cmd_seq  seq of the last VelocityCommand applied
//   bytes 6..7  supply_mv     uint16, supply voltage in mV
enum class DriveState : uint8_t {
  kDisabled = 0,        // not powered / not yet commanded
  kRunning = 1,         // following velocity commands
  kHolding = 2,         // braking on command (hold flag)
  kCommandTimeout = 3,  // stopped: no fresh VelocityCommand
  kEmergencyStop = 4,
  kFault = 5,           // see fault_flags
};
inline constexpr uint8_t kDriveStateCount = 6;
enum DriveFault : uint16_t {
  kFaultOvercurrent = 1u << 0,
  kFaultOvertemperature = 1u << 1,
  kFaultUndervoltage = 1u << 2,
  kFaultEncoder = 1u << 3,
  kFaultMotorStall = 1u << 4,
  kFaultCommandInvalid = 1u << 5,  // a VelocityCommand failed to decode
};

struct DriveStatus {
  static constexpr MsgType kType = MsgType::kDriveStatus;
  static constexpr uint8_t kVersion = 1;
  static constexpr Priority kPriority = Priority::kControl;
  DriveState state = DriveState::kDisabled;
  uint16_t fault_flags = 0;
  uint16_t last_cmd_seq = 0;
  uint16_t supply_mv = 0;
};

// ------------------------------------------------------------------------------------------------
// Attitude, drive -> its agent, with every WheelOdometry (same drive clock, same stamp): the attitude
// of the base from the IMU on the drive controller's board (an AHRS: gyro + accelerometer), so the
// agent can lay its wheel odometry on slopes (distance along the pitched heading) and give keyframes
// roll and pitch. Roll and pitch are gravity-referenced (bounded error, no drift): the base's
// orientation is Rz(yaw) * Ry(pitch) * Rx(roll) in a frame with z up against gravity (ZYX, as REP-103),
// so a positive pitch points the nose DOWN. The yaw rate is the raw gyro about z of the base (bias
// included), for a heading filter; the attitude has no absolute yaw.
//   bits  0..15  roll       int16, 1e-4 rad   |roll|  <= pi   (|code| <= 31416, larger: kMalformed)
//   bits 16..31  pitch      int16, 1e-4 rad   |pitch| <= pi/2 (|code| <= 15708, larger: kMalformed)
//   bits 32..47  yaw_rate   int16, 1e-4 rad/s about z of the base (range +-3.2767 rad/s)
//   bits 48..63  stamp_ms   uint16, drive clock in ms modulo 65536 (WheelOdometry's clock)
// encode() saturates roll to +-pi and pitch to +-pi/2, so every frame it makes decodes.
struct Attitude {
  static constexpr MsgType kType = MsgType::kAttitude;
  static constexpr uint8_t kVersion = 1;
  static constexpr Priority kPriority = Priority::kDrive;
  float roll_rad = 0;       // about x of the base, gravity-referenced
  float pitch_rad = 0;      // about y of the base (positive: nose down)
  float yaw_rate_rps = 0;   // gyro, about z of the base, counter-clockwise
  uint16_t stamp_ms = 0;    // drive clock, ms modulo 65536
};
inline constexpr int32_t kAttitudeRollCodeMax = 31416;   // pi / 1e-4
inline constexpr int32_t kAttitudePitchCodeMax = 15708;  // (pi / 2) / 1e-4

// ------------------------------------------------------------------------------------------------
// Encoding and decoding. encode() builds a classic 8-byte frame with the 29-bit identifier
// make_id(priority, kVersion, kType, dst, src).
can::Frame encode(const Heartbeat& m, NodeId src, NodeId dst);
can::Frame encode(const OdometryPose& m, NodeId src, NodeId dst);
can::Frame encode(const Ack& m, NodeId src, NodeId dst);
can::Frame encode(const KeyframeAck& m, NodeId src, NodeId dst);
can::Frame encode(const PathEvent& m, NodeId src, NodeId dst);
can::Frame encode(const ControlCommand& m, NodeId src, NodeId dst);
can::Frame encode(const VelocityCommand& m, NodeId src, NodeId dst);
can::Frame encode(const WheelOdometry& m, NodeId src, NodeId dst);
can::Frame encode(const DriveStatus& m, NodeId src, NodeId dst);
can::Frame encode(const Attitude& m, NodeId src, NodeId dst);

Status decode(const can::Frame& f, Heartbeat& out);
Status decode(const can::Frame& f, OdometryPose& out);
Status decode(const can::Frame& f, Ack& out);
Status decode(const can::Frame& f, KeyframeAck& out);
Status decode(const can::Frame& f, PathEvent& out);
Status decode(const can::Frame& f, ControlCommand& out);
Status decode(const can::Frame& f, VelocityCommand& out);
Status decode(const can::Frame& f, WheelOdometry& out);
Status decode(const can::Frame& f, DriveStatus& out);
Status decode(const can::Frame& f, Attitude& out);

// True when every field is inside the wire range (encode() would not saturate).
bool fits(const OdometryPose& m);
bool fits(const VelocityCommand& m);
bool fits(const WheelOdometry& m);
bool fits(const Attitude& m);

// The identifier of a frame of ours: kMalformed unless it is an extended data frame (no RTR/error flag).
Status decode_id(const can::Frame& f, CanId& out);

// "Heartbeat", "IsoTp", ...; nullptr for a type outside the catalog.
const char* message_name(MsgType type);

// Names and decodes any frame for a human (candump's decoded column), e.g.
//   "Heartbeat 1->0 state=exploring counter=3 errors=0x00 session=4660 uptime_ms=12345 keyframes=7"
//   "IsoTp 0->1 FF len=3060"
// Writes at most cap-1 characters plus a NUL and returns the length written (never fails; an unknown
// or malformed frame is described as such).
size_t describe_frame(const can::Frame& f, char* out, size_t cap);

}  // namespace muitare::protocol
