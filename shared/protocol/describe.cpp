// Human-readable names and fields for any frame of the catalog (candump's decoded column).
#include <cstdarg>
#include <cstdio>

#include "shared/protocol/keyframe_stream.hpp"
#include "shared/protocol/messages.hpp"

namespace muitare::protocol {
namespace {

// snprintf that appends and never overruns; returns the new length.
size_t append(char* out, size_t cap, size_t at, const char* fmt, ...) {
  if (cap == 0 || at >= cap - 1) return at;
  va_list ap;
  va_start(ap, fmt);
  const int n = std::vsnprintf(out + at, cap - at, fmt, ap);
  va_end(ap);
  if (n < 0) return at;
  const size_t end = at + static_cast<size_t>(n);
  return end < cap - 1 ? end : cap - 1;
}

const char* state_name(AgentState s) {
  static constexpr const char* kNames[] = {"booting", "idle", "exploring", "returning-home",
                                           "stopped", "emergency-stop", "fault", "home"};
  const auto i = static_cast<uint8_t>(s);
  return i < kAgentStateCount ? kNames[i] : "?";
}
const char* drive_state_name(DriveState s) {
  static constexpr const char* kNames[] = {"disabled", "running", "holding", "command-timeout",
                                           "emergency-stop", "fault"};
  const auto i = static_cast<uint8_t>(s);
  return i < kDriveStateCount ? kNames[i] : "?";
}
const char* command_name(Command c) {
  switch (c) {
    case Command::kStart: return "start";
    case Command::kStop: return "stop";
    case Command::kEmergencyStop: return "emergency-stop";
    case Command::kReturnHome: return "return-home";
    case Command::kClearEmergencyStop: return "clear-emergency-stop";
  }
  return "?";
}

size_t describe_isotp(const can::Frame& f, char* out, size_t cap, size_t n) {
  if (f.len == 0) return append(out, cap, n, " empty");
  const uint8_t pci = f.data[0] >> 4;
  switch (pci) {
    case 0: {
      size_t len = f.data[0] & 0x0F;
      if (len == 0 && f.len > 8 && f.len >= 2) len = f.data[1];
      return append(out, cap, n, " SF len=%u", static_cast<unsigned>(len));
    }
    case 1: {
      if (f.len < 2) return append(out, cap, n, " FF truncated");
      uint32_t len = static_cast<uint32_t>(f.data[0] & 0x0F) << 8 | f.data[1];
      if (len == 0 && f.len >= 6)
        len = static_cast<uint32_t>(f.data[2]) << 24 | static_cast<uint32_t>(f.data[3]) << 16 |
              static_cast<uint32_t>(f.data[4]) << 8 | f.data[5];
      return append(out, cap, n, " FF len=%lu", static_cast<unsigned long>(len));
    }
    case 2: return append(out, cap, n, " CF sn=%u", static_cast<unsigned>(f.data[0] & 0x0F));
    case 3: {
      static constexpr const char* kFs[] = {"CTS", "WAIT", "OVFLW"};
      const uint8_t fs = f.data[0] & 0x0F;
      if (f.len < 3) return append(out, cap, n, " FC truncated");
      return append(out, cap, n, " FC %s bs=%u stmin=0x%02X", fs < 3 ? kFs[fs] : "invalid",
                    static_cast<unsigned>(f.data[1]), static_cast<unsigned>(f.data[2]));
    }
    default: return append(out, cap, n, " invalid PCI 0x%X", static_cast<unsigned>(pci));
  }
}

}  // namespace

size_t describe_frame(const can::Frame& f, char* out, size_t cap) {
  if (out == nullptr || cap == 0) return 0;
  out[0] = '\0';
  CanId id;
  if (decode_id(f, id) != Status::kOk) return append(out, cap, 0, "not a muitare frame");
  const char* name = message_name(id.type);
  if (name == nullptr)
    return append(out, cap, 0, "unknown type 0x%02X %u->%u", static_cast<unsigned>(id.type),
                  static_cast<unsigned>(id.src), static_cast<unsigned>(id.dst));
  size_t n = append(out, cap, 0, "%s %u->%u", name, static_cast<unsigned>(id.src), static_cast<unsigned>(id.dst));
  Status s = Status::kOk;
  switch (id.type) {
    case MsgType::kHeartbeat: {
      Heartbeat m;
      if ((s = decode(f, m)) == Status::kOk)
        return append(out, cap, n, " state=%s counter=%u errors=0x%02X session=%u uptime_ms=%lu keyframes=%u",
                      state_name(m.state), static_cast<unsigned>(m.counter), static_cast<unsigned>(m.error_flags),
                      static_cast<unsigned>(m.session), static_cast<unsigned long>(m.uptime_ms),
                      static_cast<unsigned>(m.keyframes_sent));
      break;
    }
    case MsgType::kOdometryPose: {
      OdometryPose m;
      if ((s = decode(f, m)) == Status::kOk)
        return append(out, cap, n, " x=%.2f y=%.2f z=%.1f yaw=%.3f stamp_ms%%4096=%lu", static_cast<double>(m.x),
                      static_cast<double>(m.y), static_cast<double>(m.z), static_cast<double>(m.yaw),
                      static_cast<unsigned long>(m.stamp_ms));
      break;
    }
    case MsgType::kAck: {
      Ack m;
      if ((s = decode(f, m)) == Status::kOk) {
        const char* acked = message_name(m.acked_type);
        return append(out, cap, n, " of=%s code=%s seq=%u detail=%lu", acked ? acked : "?", to_string(m.code),
                      static_cast<unsigned>(m.seq), static_cast<unsigned long>(m.detail));
      }
      break;
    }
    case MsgType::kKeyframeAck: {
      KeyframeAck m;
      if ((s = decode(f, m)) == Status::kOk)
        return append(out, cap, n, " session=%u keyframe=%lu window=%u done=0x%02x", static_cast<unsigned>(m.session),
                      static_cast<unsigned long>(m.keyframe_id), static_cast<unsigned>(m.window),
                      static_cast<unsigned>(m.done));
      break;
    }
    case MsgType::kPathEvent: {
      PathEvent m;
      if ((s = decode(f, m)) == Status::kOk)
        return append(out, cap, n, " event=blocked path=%lu reasons=0x%x backoffs=%u session=%u",
                      static_cast<unsigned long>(m.sequence), static_cast<unsigned>(m.reasons),
                      static_cast<unsigned>(m.backoffs), static_cast<unsigned>(m.session));
      break;
    }
    case MsgType::kControlCommand: {
      ControlCommand m;
      if ((s = decode(f, m)) == Status::kOk)
        return append(out, cap, n, " command=%s session=%u seq=%u", command_name(m.command),
                      static_cast<unsigned>(m.session), static_cast<unsigned>(m.seq));
      break;
    }
    case MsgType::kVelocityCommand: {
      VelocityCommand m;
      if ((s = decode(f, m)) == Status::kOk)
        return append(out, cap, n, " forward=%.3f yaw_rate=%.3f seq=%u timeout_ms=%u%s",
                      static_cast<double>(m.forward_mps), static_cast<double>(m.yaw_rate_rps),
                      static_cast<unsigned>(m.seq), static_cast<unsigned>(m.timeout_ms), m.hold ? " hold" : "");
      break;
    }
    case MsgType::kWheelOdometry: {
      WheelOdometry m;
      if ((s = decode(f, m)) == Status::kOk)
        return append(out, cap, n, " forward=%.3f yaw_rate=%.3f stamp_ms=%u seq=%u flags=0x%02X",
                      static_cast<double>(m.forward_mps), static_cast<double>(m.yaw_rate_rps),
                      static_cast<unsigned>(m.stamp_ms), static_cast<unsigned>(m.seq),
                      static_cast<unsigned>(m.flags));
      break;
    }
    case MsgType::kDriveStatus: {
      DriveStatus m;
      if ((s = decode(f, m)) == Status::kOk)
        return append(out, cap, n, " state=%s faults=0x%04X last_cmd_seq=%u supply_mv=%u",
                      drive_state_name(m.state), static_cast<unsigned>(m.fault_flags),
                      static_cast<unsigned>(m.last_cmd_seq), static_cast<unsigned>(m.supply_mv));
      break;
    }
    case MsgType::kAttitude: {
      Attitude m;
      if ((s = decode(f, m)) == Status::kOk)
        return append(out, cap, n, " roll=%.4f pitch=%.4f yaw_rate=%.4f stamp_ms=%u", static_cast<double>(m.roll_rad),
                      static_cast<double>(m.pitch_rad), static_cast<double>(m.yaw_rate_rps),
                      static_cast<unsigned>(m.stamp_ms));
      break;
    }
    case MsgType::kKeyframeHead:
    case MsgType::kKeyframeData: {
      KeyframeStreamFrame m;
      if ((s = decode_keyframe_stream(f, m)) != Status::kOk) break;
      const KeyframeChunkHeader& h = m.chunk.header;
      if (m.head)
        return append(out, cap, n, " session=%u keyframe=%lu chunks=%u points=%u stamp_us=%llu", static_cast<unsigned>(h.session),
                      static_cast<unsigned long>(h.keyframe_id), static_cast<unsigned>(h.chunk_count),
                      static_cast<unsigned>(m.total_points), static_cast<unsigned long long>(h.stamp_us));
      return append(out, cap, n, " session=%u keyframe=%lu chunk=%u points=%u", static_cast<unsigned>(h.session),
                    static_cast<unsigned long>(h.keyframe_id), static_cast<unsigned>(h.chunk_index),
                    static_cast<unsigned>(m.chunk.point_count));
    }
    case MsgType::kIsoTpPhysical:
    case MsgType::kIsoTpFunctional:
      return describe_isotp(f, out, cap, n);
  }
  return append(out, cap, n, " malformed (%s)", to_string(s));
}

}  // namespace muitare::protocol
