// Encoding and decoding of the single-frame messages (layouts in messages.hpp and muitare.dbc).
#include "shared/protocol/messages.hpp"

#include <cmath>
#include <cstring>

#include "shared/protocol/wire.hpp"

namespace muitare::protocol {
namespace {

constexpr float kTwoPi = 6.283185307179586f;
constexpr float kYawStep = kTwoPi / 4096.0f;

// The 8 payload bytes as one little-endian 64-bit word: bit k of the DBC layout is bit k here.
class Bits {
 public:
  Bits() = default;
  explicit Bits(const uint8_t* data) { std::memcpy(&w_, data, 8); }
  void put(unsigned start, unsigned len, uint64_t v) {
    const uint64_t mask = len == 64 ? ~0ull : ((1ull << len) - 1);
    w_ = (w_ & ~(mask << start)) | ((v & mask) << start);
  }
  uint64_t get(unsigned start, unsigned len) const {
    const uint64_t mask = len == 64 ? ~0ull : ((1ull << len) - 1);
    return (w_ >> start) & mask;
  }
  int64_t get_signed(unsigned start, unsigned len) const {
    const uint64_t v = get(start, len);
    const uint64_t sign = 1ull << (len - 1);
    return static_cast<int64_t>(v ^ sign) - static_cast<int64_t>(sign);
  }
  void store(uint8_t* data) const { std::memcpy(data, &w_, 8); }

 private:
  uint64_t w_ = 0;
};

template <typename M>
can::Frame frame_of(const Bits& b, NodeId src, NodeId dst, Priority prio = M::kPriority) {
  uint8_t data[kMessageBytes];
  b.store(data);
  return can::make_frame(make_id(prio, M::kVersion, M::kType, dst, src), data, kMessageBytes, false);
}

// Identifier and length checks every decoder shares.
template <typename M>
Status check(const can::Frame& f, Bits& out) {
  CanId id;
  if (Status s = decode_id(f, id); s != Status::kOk) return s;
  if (id.type != M::kType) return Status::kUnsupported;
  if (id.version != M::kVersion) return Status::kBadVersion;
  if (f.len != kMessageBytes) return Status::kMalformed;
  out = Bits(f.data);
  return Status::kOk;
}

int32_t to_i16(float v, float step) { return wire::quantize(v, step, -32768, 32767); }

uint32_t yaw_code(float yaw) {
  if (!std::isfinite(yaw)) return 0;
  // In steps, then wrapped; single precision (no doubles on the MCU). |yaw| beyond ~2^11 turns loses
  // resolution, far outside any angle an odometry filter keeps.
  const float steps = std::nearbyint(yaw / kYawStep);
  const float wrapped = steps - 4096.0f * std::floor(steps / 4096.0f);
  return static_cast<uint32_t>(static_cast<int32_t>(wrapped)) & 0xFFFu;
}

bool within(float v, float limit) { return std::isfinite(v) && std::fabs(v) <= limit; }

}  // namespace

uint32_t unwrap_stamp_ms(uint32_t stamp_mod, uint32_t reference_ms) {
  const uint32_t m = kOdometryStampModulo;
  const uint32_t ref_mod = reference_ms % m;
  int32_t d = static_cast<int32_t>(stamp_mod % m) - static_cast<int32_t>(ref_mod);
  if (d > static_cast<int32_t>(m / 2)) d -= static_cast<int32_t>(m);
  if (d < -static_cast<int32_t>(m / 2)) d += static_cast<int32_t>(m);
  return reference_ms + static_cast<uint32_t>(d);  // modular arithmetic on purpose
}

Status decode_id(const can::Frame& f, CanId& out) {
  if ((f.can_id & CAN_EFF_FLAG) == 0) return Status::kMalformed;
  if ((f.can_id & (CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0) return Status::kMalformed;
  if (f.len > CANFD_MAX_DLEN) return Status::kMalformed;
  out = parse_id(f.can_id & CAN_EFF_MASK);
  return Status::kOk;
}

// --- Heartbeat ---
can::Frame encode(const Heartbeat& m, NodeId src, NodeId dst) {
  Bits b;
  b.put(0, 4, static_cast<uint8_t>(m.state));
  b.put(4, 4, m.counter);
  b.put(8, 8, m.error_flags);
  b.put(16, 16, m.session);
  b.put(32, 24, m.uptime_ms);
  b.put(56, 8, m.keyframes_sent);
  return frame_of<Heartbeat>(b, src, dst);
}
Status decode(const can::Frame& f, Heartbeat& out) {
  Bits b;
  if (Status s = check<Heartbeat>(f, b); s != Status::kOk) return s;
  if (b.get(0, 4) >= kAgentStateCount || b.get(16, 16) == 0) return Status::kMalformed;
  out.state = static_cast<AgentState>(b.get(0, 4));
  out.counter = static_cast<uint8_t>(b.get(4, 4));
  out.error_flags = static_cast<uint8_t>(b.get(8, 8));
  out.session = static_cast<uint16_t>(b.get(16, 16));
  out.uptime_ms = static_cast<uint32_t>(b.get(32, 24));
  out.keyframes_sent = static_cast<uint8_t>(b.get(56, 8));
  return Status::kOk;
}

// --- OdometryPose ---
can::Frame encode(const OdometryPose& m, NodeId src, NodeId dst) {
  Bits b;
  b.put(0, 16, static_cast<uint64_t>(to_i16(m.x, 0.01f)));
  b.put(16, 16, static_cast<uint64_t>(to_i16(m.y, 0.01f)));
  b.put(32, 12, yaw_code(m.yaw));
  b.put(44, 8, static_cast<uint64_t>(wire::quantize(m.z, 0.1f, -127, 127)));
  b.put(52, 12, m.stamp_ms % kOdometryStampModulo);
  return frame_of<OdometryPose>(b, src, dst);
}
Status decode(const can::Frame& f, OdometryPose& out) {
  Bits b;
  if (Status s = check<OdometryPose>(f, b); s != Status::kOk) return s;
  if (b.get_signed(44, 8) == -128) return Status::kMalformed;  // not produced by the encoder
  out.x = static_cast<float>(b.get_signed(0, 16)) * 0.01f;
  out.y = static_cast<float>(b.get_signed(16, 16)) * 0.01f;
  out.yaw = static_cast<float>(b.get(32, 12)) * kYawStep;
  out.z = static_cast<float>(b.get_signed(44, 8)) * 0.1f;
  out.stamp_ms = static_cast<uint32_t>(b.get(52, 12));
  return Status::kOk;
}
bool fits(const OdometryPose& m) {
  return within(m.x, 327.67f) && within(m.y, 327.67f) && within(m.z, 12.7f) && std::isfinite(m.yaw);
}

// --- Ack ---
can::Frame encode(const Ack& m, NodeId src, NodeId dst) {
  Bits b;
  b.put(0, 8, static_cast<uint8_t>(m.acked_type));
  b.put(8, 8, static_cast<uint8_t>(m.code));
  b.put(16, 16, m.seq);
  b.put(32, 32, m.detail);
  return frame_of<Ack>(b, src, dst);
}
Status decode(const can::Frame& f, Ack& out) {
  Bits b;
  if (Status s = check<Ack>(f, b); s != Status::kOk) return s;
  if (b.get(8, 8) > static_cast<uint8_t>(Status::kStale)) return Status::kMalformed;
  out.acked_type = static_cast<MsgType>(b.get(0, 8));
  out.code = static_cast<Status>(b.get(8, 8));
  out.seq = static_cast<uint16_t>(b.get(16, 16));
  out.detail = static_cast<uint32_t>(b.get(32, 32));
  return Status::kOk;
}

// --- KeyframeAck ---
can::Frame encode(const KeyframeAck& m, NodeId src, NodeId dst) {
  Bits b;
  b.put(0, 16, m.session);
  b.put(16, 32, m.keyframe_id);
  b.put(48, 8, m.done);
  b.put(56, 5, m.window);
  return frame_of<KeyframeAck>(b, src, dst);
}
Status decode(const can::Frame& f, KeyframeAck& out) {
  Bits b;
  if (Status s = check<KeyframeAck>(f, b); s != Status::kOk) return s;
  if (b.get(61, 3) != 0 || b.get(0, 16) == 0) return Status::kMalformed;
  out.session = static_cast<uint16_t>(b.get(0, 16));
  out.keyframe_id = static_cast<uint32_t>(b.get(16, 32));
  out.done = static_cast<uint8_t>(b.get(48, 8));
  out.window = static_cast<uint8_t>(b.get(56, 5));
  return Status::kOk;
}

// --- PathEvent ---
can::Frame encode(const PathEvent& m, NodeId src, NodeId dst) {
  Bits b;
  b.put(0, 32, m.sequence);
  b.put(32, 4, static_cast<uint8_t>(m.event));
  b.put(36, 4, m.reasons);
  b.put(40, 8, m.backoffs);
  b.put(48, 16, m.session);
  return frame_of<PathEvent>(b, src, dst);
}
Status decode(const can::Frame& f, PathEvent& out) {
  Bits b;
  if (Status s = check<PathEvent>(f, b); s != Status::kOk) return s;
  if (b.get(32, 4) != static_cast<uint8_t>(PathEventKind::kBlocked) || b.get(48, 16) == 0) return Status::kMalformed;
  out.sequence = static_cast<uint32_t>(b.get(0, 32));
  out.event = static_cast<PathEventKind>(b.get(32, 4));
  out.reasons = static_cast<uint8_t>(b.get(36, 4));
  out.backoffs = static_cast<uint8_t>(b.get(40, 8));
  out.session = static_cast<uint16_t>(b.get(48, 16));
  return Status::kOk;
}

// --- ControlCommand ---
can::Frame encode(const ControlCommand& m, NodeId src, NodeId dst) {
  Bits b;
  b.put(0, 8, static_cast<uint8_t>(m.command));
  b.put(16, 16, m.session);
  b.put(32, 16, m.seq);
  const Priority p = m.command == Command::kEmergencyStop ? Priority::kEmergency : ControlCommand::kPriority;
  return frame_of<ControlCommand>(b, src, dst, p);
}
Status decode(const can::Frame& f, ControlCommand& out) {
  Bits b;
  if (Status s = check<ControlCommand>(f, b); s != Status::kOk) return s;
  const uint64_t cmd = b.get(0, 8);
  if (cmd < 1 || cmd > 5 || b.get(8, 8) != 0 || b.get(48, 16) != 0) return Status::kMalformed;
  out.command = static_cast<Command>(cmd);
  out.session = static_cast<uint16_t>(b.get(16, 16));
  out.seq = static_cast<uint16_t>(b.get(32, 16));
  return Status::kOk;
}

// --- VelocityCommand ---
can::Frame encode(const VelocityCommand& m, NodeId src, NodeId dst) {
  Bits b;
  b.put(0, 16, static_cast<uint64_t>(to_i16(m.forward_mps, 0.001f)));
  b.put(16, 16, static_cast<uint64_t>(to_i16(m.yaw_rate_rps, 0.001f)));
  b.put(32, 16, m.seq);
  const uint32_t t = (static_cast<uint32_t>(m.timeout_ms) + 5) / 10;
  b.put(48, 8, t > 255 ? 255 : t);
  b.put(56, 1, m.hold ? 1 : 0);
  return frame_of<VelocityCommand>(b, src, dst);
}
Status decode(const can::Frame& f, VelocityCommand& out) {
  Bits b;
  if (Status s = check<VelocityCommand>(f, b); s != Status::kOk) return s;
  if (b.get(57, 7) != 0) return Status::kMalformed;
  out.forward_mps = static_cast<float>(b.get_signed(0, 16)) * 0.001f;
  out.yaw_rate_rps = static_cast<float>(b.get_signed(16, 16)) * 0.001f;
  out.seq = static_cast<uint16_t>(b.get(32, 16));
  out.timeout_ms = static_cast<uint16_t>(b.get(48, 8) * 10);
  out.hold = b.get(56, 1) != 0;
  return Status::kOk;
}
bool fits(const VelocityCommand& m) {
  return within(m.forward_mps, 32.767f) && within(m.yaw_rate_rps, 32.767f) && m.timeout_ms <= 2550;
}

// --- WheelOdometry ---
can::Frame encode(const WheelOdometry& m, NodeId src, NodeId dst) {
  Bits b;
  b.put(0, 16, static_cast<uint64_t>(to_i16(m.forward_mps, 0.001f)));
  b.put(16, 16, static_cast<uint64_t>(to_i16(m.yaw_rate_rps, 0.001f)));
  b.put(32, 16, m.stamp_ms);
  b.put(48, 8, m.seq);
  b.put(56, 8, m.flags);
  return frame_of<WheelOdometry>(b, src, dst);
}
Status decode(const can::Frame& f, WheelOdometry& out) {
  Bits b;
  if (Status s = check<WheelOdometry>(f, b); s != Status::kOk) return s;
  if (b.get(58, 6) != 0) return Status::kMalformed;
  out.forward_mps = static_cast<float>(b.get_signed(0, 16)) * 0.001f;
  out.yaw_rate_rps = static_cast<float>(b.get_signed(16, 16)) * 0.001f;
  out.stamp_ms = static_cast<uint16_t>(b.get(32, 16));
  out.seq = static_cast<uint8_t>(b.get(48, 8));
  out.flags = static_cast<uint8_t>(b.get(56, 8));
  return Status::kOk;
}
bool fits(const WheelOdometry& m) {
  return within(m.forward_mps, 32.767f) && within(m.yaw_rate_rps, 32.767f) && (m.flags & ~0x3u) == 0;
}

// --- DriveStatus ---
can::Frame encode(const DriveStatus& m, NodeId src, NodeId dst) {
  Bits b;
  b.put(0, 8, static_cast<uint8_t>(m.state));
  b.put(16, 16, m.fault_flags);
  b.put(32, 16, m.last_cmd_seq);
  b.put(48, 16, m.supply_mv);
  return frame_of<DriveStatus>(b, src, dst);
}
Status decode(const can::Frame& f, DriveStatus& out) {
  Bits b;
  if (Status s = check<DriveStatus>(f, b); s != Status::kOk) return s;
  if (b.get(0, 8) >= kDriveStateCount || b.get(8, 8) != 0 || b.get(22, 10) != 0) return Status::kMalformed;
  out.state = static_cast<DriveState>(b.get(0, 8));
  out.fault_flags = static_cast<uint16_t>(b.get(16, 16));
  out.last_cmd_seq = static_cast<uint16_t>(b.get(32, 16));
  out.supply_mv = static_cast<uint16_t>(b.get(48, 16));
  return Status::kOk;
}

// --- Attitude ---
can::Frame encode(const Attitude& m, NodeId src, NodeId dst) {
  Bits b;
  b.put(0, 16, static_cast<uint64_t>(wire::quantize(m.roll_rad, 1e-4f, -kAttitudeRollCodeMax, kAttitudeRollCodeMax)));
  b.put(16, 16,
        static_cast<uint64_t>(wire::quantize(m.pitch_rad, 1e-4f, -kAttitudePitchCodeMax, kAttitudePitchCodeMax)));
  b.put(32, 16, static_cast<uint64_t>(to_i16(m.yaw_rate_rps, 1e-4f)));
  b.put(48, 16, m.stamp_ms);
  return frame_of<Attitude>(b, src, dst);
}
Status decode(const can::Frame& f, Attitude& out) {
  Bits b;
  if (Status s = check<Attitude>(f, b); s != Status::kOk) return s;
  const int64_t roll = b.get_signed(0, 16), pitch = b.get_signed(16, 16);
  if (roll < -kAttitudeRollCodeMax || roll > kAttitudeRollCodeMax) return Status::kMalformed;
  if (pitch < -kAttitudePitchCodeMax || pitch > kAttitudePitchCodeMax) return Status::kMalformed;
  out.roll_rad = static_cast<float>(roll) * 1e-4f;
  out.pitch_rad = static_cast<float>(pitch) * 1e-4f;
  out.yaw_rate_rps = static_cast<float>(b.get_signed(32, 16)) * 1e-4f;
  out.stamp_ms = static_cast<uint16_t>(b.get(48, 16));
  return Status::kOk;
}
bool fits(const Attitude& m) {
  return within(m.roll_rad, 3.1416f) && within(m.pitch_rad, 1.5708f) && within(m.yaw_rate_rps, 3.2767f);
}

const char* message_name(MsgType type) {
  switch (type) {
    case MsgType::kHeartbeat: return "Heartbeat";
    case MsgType::kOdometryPose: return "OdometryPose";
    case MsgType::kAck: return "Ack";
    case MsgType::kKeyframeAck: return "KeyframeAck";
    case MsgType::kPathEvent: return "PathEvent";
    case MsgType::kControlCommand: return "ControlCommand";
    case MsgType::kVelocityCommand: return "VelocityCommand";
    case MsgType::kWheelOdometry: return "WheelOdometry";
    case MsgType::kDriveStatus: return "DriveStatus";
    case MsgType::kAttitude: return "Attitude";
    case MsgType::kKeyframeHead: return "KeyframeHead";
    case MsgType::kKeyframeData: return "KeyframeData";
    case MsgType::kIsoTpPhysical: return "IsoTp";
    case MsgType::kIsoTpFunctional: return "IsoTpFunctional";
  }
  return nullptr;
}

}  // namespace muitare::protocol
