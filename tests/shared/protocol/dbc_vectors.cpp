// Writes frames produced by our encoder, one a line, with the signal values our decoder reads back:
//   <29-bit id hex> <data hex> <signal>=<value> ...
// check_dbc.py decodes the same bytes with canmatrix and the DBC file and compares (so the DBC, the
// encoder and the decoder agree). Deterministic: a fixed seed.
#include <cstdio>
#include <random>

#include "shared/protocol/messages.hpp"

using namespace muitare;
using namespace muitare::protocol;

namespace {

void head(const can::Frame& f) {
  std::printf("%08X ", static_cast<unsigned>(can::raw_id(f)));
  for (int i = 0; i < f.len; ++i) std::printf("%02X", f.data[i]);
}

template <typename M>
M decoded(const can::Frame& f) {
  M m;
  if (decode(f, m) != Status::kOk) {
    std::fprintf(stderr, "our own frame did not decode\n");
    std::exit(1);
  }
  return m;
}

}  // namespace

int main() {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  constexpr NodeId kAgent = 1, kDrive = drive_node_of(1);
  for (int i = 0; i < 64; ++i) {
    Heartbeat h;
    h.state = static_cast<AgentState>(rng() % kAgentStateCount);
    h.counter = static_cast<uint8_t>(rng() % 16);
    h.error_flags = static_cast<uint8_t>(rng());
    h.session = static_cast<uint16_t>(1 + rng() % 65535);
    h.uptime_ms = static_cast<uint32_t>(rng());
    h.keyframes_sent = static_cast<uint8_t>(rng());
    can::Frame f = encode(h, kAgent, kServerNode);
    Heartbeat d = decoded<Heartbeat>(f);
    head(f);
    std::printf(" state=%u counter=%u error_flags=%u session=%u uptime_ms=%u keyframes_sent=%u\n",
                unsigned(d.state), unsigned(d.counter), unsigned(d.error_flags), unsigned(d.session),
                unsigned(d.uptime_ms), unsigned(d.keyframes_sent));

    OdometryPose o{u(rng) * 330, u(rng) * 330, u(rng) * 13, u(rng) * 7, static_cast<uint32_t>(rng())};
    f = encode(o, kAgent, kServerNode);
    OdometryPose od = decoded<OdometryPose>(f);
    head(f);
    std::printf(" x=%.9g y=%.9g yaw=%.9g z=%.9g stamp_ms=%u\n", double(od.x), double(od.y), double(od.yaw),
                double(od.z), unsigned(od.stamp_ms));

    Ack a{static_cast<MsgType>(rng()), static_cast<Status>(rng() % 14), static_cast<uint16_t>(rng()),
          static_cast<uint32_t>(rng())};
    f = encode(a, kAgent, kServerNode);
    Ack ad = decoded<Ack>(f);
    head(f);
    std::printf(" acked_type=%u code=%u seq=%u detail=%u\n", unsigned(ad.acked_type), unsigned(ad.code),
                unsigned(ad.seq), unsigned(ad.detail));

    KeyframeAck ka{static_cast<uint16_t>(1 + rng() % 65535), static_cast<uint32_t>(rng()), static_cast<uint8_t>(rng()),
                   static_cast<uint8_t>(rng() % kKeyframeAckWindows)};
    f = encode(ka, kServerNode, kAgent);
    KeyframeAck kad = decoded<KeyframeAck>(f);
    head(f);
    std::printf(" session=%u keyframe_id=%u done=%u window=%u\n", unsigned(kad.session), unsigned(kad.keyframe_id),
                unsigned(kad.done), unsigned(kad.window));

    ControlCommand c{static_cast<Command>(1 + rng() % 5), static_cast<uint16_t>(rng()), static_cast<uint16_t>(rng())};
    f = c.command == Command::kEmergencyStop ? encode(c, kServerNode, kBroadcast) : encode(c, kServerNode, kAgent);
    ControlCommand cd = decoded<ControlCommand>(f);
    head(f);
    std::printf(" command=%u session=%u seq=%u\n", unsigned(cd.command), unsigned(cd.session), unsigned(cd.seq));

    VelocityCommand v{u(rng) * 33, u(rng) * 33, static_cast<uint16_t>(rng()), static_cast<uint16_t>(rng() % 2600),
                      (rng() & 1) != 0};
    f = encode(v, kAgent, kDrive);
    VelocityCommand vd = decoded<VelocityCommand>(f);
    head(f);
    std::printf(" forward=%.9g yaw_rate=%.9g seq=%u timeout=%u hold=%u\n", double(vd.forward_mps),
                double(vd.yaw_rate_rps), unsigned(vd.seq), unsigned(vd.timeout_ms), unsigned(vd.hold));

    WheelOdometry w{u(rng) * 5, u(rng) * 3, static_cast<uint16_t>(rng()), static_cast<uint8_t>(rng()),
                    static_cast<uint8_t>(rng() % 4)};
    f = encode(w, kDrive, kAgent);
    WheelOdometry wd = decoded<WheelOdometry>(f);
    head(f);
    std::printf(" forward=%.9g yaw_rate=%.9g stamp_ms=%u seq=%u stalled=%u slip=%u\n", double(wd.forward_mps),
                double(wd.yaw_rate_rps), unsigned(wd.stamp_ms), unsigned(wd.seq), unsigned(wd.flags & 1),
                unsigned((wd.flags >> 1) & 1));

    DriveStatus s{static_cast<DriveState>(rng() % kDriveStateCount), static_cast<uint16_t>(rng() % 64),
                  static_cast<uint16_t>(rng()), static_cast<uint16_t>(rng())};
    f = encode(s, kDrive, kAgent);
    DriveStatus sd = decoded<DriveStatus>(f);
    head(f);
    std::printf(" state=%u fault_flags=%u last_cmd_seq=%u supply=%u\n", unsigned(sd.state),
                unsigned(sd.fault_flags), unsigned(sd.last_cmd_seq), unsigned(sd.supply_mv));

    Attitude at{u(rng) * 3.3f, u(rng) * 1.7f, u(rng) * 3.4f, static_cast<uint16_t>(rng())};
    f = encode(at, kDrive, kAgent);
    Attitude atd = decoded<Attitude>(f);
    head(f);
    std::printf(" roll=%.9g pitch=%.9g yaw_rate=%.9g stamp_ms=%u\n", double(atd.roll_rad), double(atd.pitch_rad),
                double(atd.yaw_rate_rps), unsigned(atd.stamp_ms));

    // Session 6, drawn last so the earlier messages' vectors are the ones they were.
    PathEvent pe{static_cast<uint32_t>(rng()), PathEventKind::kBlocked, static_cast<uint8_t>(rng() % 4),
                 static_cast<uint8_t>(rng()), static_cast<uint16_t>(1 + rng() % 65535)};
    f = encode(pe, kAgent, kServerNode);
    PathEvent ped = decoded<PathEvent>(f);
    head(f);
    std::printf(" sequence=%u event=%u reasons=%u backoffs=%u session=%u\n", unsigned(ped.sequence), unsigned(ped.event),
                unsigned(ped.reasons), unsigned(ped.backoffs), unsigned(ped.session));
  }
  return 0;
}
