#include "shared/protocol/messages.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>

namespace muitare::protocol {
namespace {

constexpr float kPi = 3.14159265358979f;

std::string describe(const can::Frame& f) {
  char buf[200];
  describe_frame(f, buf, sizeof buf);
  return buf;
}

// The checks every fixed-length message shares: one byte short is malformed, another message version is
// refused, and a decoder of another message type does not take it. f is a valid frame of Msg.
template <class Msg, class Other>
void expect_length_version_and_type_checked(const can::Frame& f) {
  Msg d;
  can::Frame short_frame = f;
  short_frame.len = static_cast<uint8_t>(f.len - 1);
  EXPECT_EQ(decode(short_frame, d), Status::kMalformed);
  can::Frame other_version = f;
  other_version.can_id = (other_version.can_id & ~(0x3u << 24)) | (2u << 24);
  EXPECT_EQ(decode(other_version, d), Status::kBadVersion);
  Other other;
  EXPECT_EQ(decode(f, other), Status::kUnsupported);
}

TEST(Ids, LayoutFieldByField) {
  const uint32_t id = make_id(Priority::kControl, 1, MsgType::kControlCommand, 3, 0);
  EXPECT_EQ(id, (1u << 26) | (1u << 24) | (0x20u << 16) | (3u << 8) | 0u);
  const CanId c = parse_id(id);
  EXPECT_EQ(c.priority, Priority::kControl);
  EXPECT_EQ(c.version, 1);
  EXPECT_EQ(c.type, MsgType::kControlCommand);
  EXPECT_EQ(c.dst, 3);
  EXPECT_EQ(c.src, 0);
  EXPECT_EQ(isotp_id(0x00, 0x05), 0x18DA0005u);
  EXPECT_EQ(drive_node_of(3), 0x43);
  EXPECT_TRUE(is_drive(0x43));
  EXPECT_FALSE(is_agent(0x43));
  EXPECT_EQ(agent_of_drive(0x43), 3);
  // Lower priority number wins arbitration: an emergency stop beats everything else.
  EXPECT_LT(make_id(Priority::kEmergency, 1, MsgType::kControlCommand, 0xFF, 0),
            make_id(Priority::kControl, 1, MsgType::kHeartbeat, 0, 1));
}

TEST(Messages, HeartbeatRoundTrip) {
  Heartbeat m;
  m.state = AgentState::kExploring;
  m.counter = 13;
  m.error_flags = kErrLidar | kErrIsoTp;
  m.session = 0xBEEF;
  m.uptime_ms = 0x01234567;  // only the low 24 bits travel
  m.keyframes_sent = 200;
  const can::Frame f = encode(m, 2, kServerNode);
  EXPECT_EQ(f.len, 8);
  EXPECT_FALSE(can::is_fd(f));
  EXPECT_EQ(can::raw_id(f), make_id(Priority::kStatus, 1, MsgType::kHeartbeat, 0, 2));
  Heartbeat d;
  ASSERT_EQ(decode(f, d), Status::kOk);
  EXPECT_EQ(d.state, m.state);
  EXPECT_EQ(d.counter, 13);
  EXPECT_EQ(d.error_flags, m.error_flags);
  EXPECT_EQ(d.session, 0xBEEF);
  EXPECT_EQ(d.uptime_ms, 0x234567u);
  EXPECT_EQ(d.keyframes_sent, 200);
  EXPECT_EQ(describe(f),
            "Heartbeat 2->0 state=exploring counter=13 errors=0x09 session=48879 uptime_ms=2311527 keyframes=200");
}

TEST(Messages, OdometryPoseRoundTripWithinResolution) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> xy(-327.6f, 327.6f), z(-12.6f, 12.6f), yaw(-10.0f, 10.0f);
  for (int i = 0; i < 2000; ++i) {
    OdometryPose m{xy(rng), xy(rng), z(rng), yaw(rng), static_cast<uint32_t>(rng())};
    ASSERT_TRUE(fits(m));
    OdometryPose d;
    ASSERT_EQ(decode(encode(m, 1, 0), d), Status::kOk);
    EXPECT_NEAR(d.x, m.x, 0.005f + 1e-4f);
    EXPECT_NEAR(d.y, m.y, 0.005f + 1e-4f);
    EXPECT_NEAR(d.z, m.z, 0.05f + 1e-4f);
    float dyaw = std::remainder(d.yaw - m.yaw, 2 * kPi);
    EXPECT_LE(std::fabs(dyaw), kPi / 4096 + 1e-4f);
    EXPECT_GE(d.yaw, 0.0f);
    EXPECT_LT(d.yaw, 2 * kPi);
    EXPECT_EQ(d.stamp_ms, m.stamp_ms % 4096);
    EXPECT_EQ(unwrap_stamp_ms(d.stamp_ms, m.stamp_ms + 1500), m.stamp_ms);
    EXPECT_EQ(unwrap_stamp_ms(d.stamp_ms, m.stamp_ms - 1500), m.stamp_ms);
  }
}

TEST(Messages, OdometryPoseSaturatesAndSaysSo) {
  OdometryPose m{500.0f, -500.0f, 40.0f, NAN, 7};
  EXPECT_FALSE(fits(m));
  OdometryPose d;
  ASSERT_EQ(decode(encode(m, 1, 0), d), Status::kOk);
  EXPECT_FLOAT_EQ(d.x, 327.67f);
  EXPECT_FLOAT_EQ(d.y, -327.68f);
  EXPECT_FLOAT_EQ(d.z, 12.7f);
  EXPECT_FLOAT_EQ(d.yaw, 0.0f);
  OdometryPose nan_pose{NAN, 0, 0, 0, 0};
  EXPECT_FALSE(fits(nan_pose));
}

TEST(Messages, AckControlVelocityWheelDriveRoundTrip) {
  Ack a{MsgType::kControlCommand, Status::kStale, 77, 0xDEADBEEF};
  Ack ad;
  ASSERT_EQ(decode(encode(a, 1, 0), ad), Status::kOk);
  EXPECT_EQ(ad.acked_type, a.acked_type);
  EXPECT_EQ(ad.code, Status::kStale);
  EXPECT_EQ(ad.seq, 77);
  EXPECT_EQ(ad.detail, 0xDEADBEEFu);

  ControlCommand c{Command::kReturnHome, 0x1234, 9};
  ControlCommand cd;
  can::Frame cf = encode(c, 0, 3);
  EXPECT_EQ(parse_id(can::raw_id(cf)).priority, Priority::kControl);
  ASSERT_EQ(decode(cf, cd), Status::kOk);
  EXPECT_EQ(cd.command, Command::kReturnHome);
  EXPECT_EQ(cd.session, 0x1234);
  EXPECT_EQ(cd.seq, 9);
  c.command = Command::kEmergencyStop;
  cf = encode(c, 0, kBroadcast);
  EXPECT_EQ(parse_id(can::raw_id(cf)).priority, Priority::kEmergency);
  EXPECT_EQ(describe(cf), "ControlCommand 0->255 command=emergency-stop session=4660 seq=9");

  VelocityCommand v{1.234f, -0.5f, 65535, 250, true};
  ASSERT_TRUE(fits(v));
  VelocityCommand vd;
  ASSERT_EQ(decode(encode(v, 1, drive_node_of(1)), vd), Status::kOk);
  EXPECT_NEAR(vd.forward_mps, 1.234f, 1e-6f);
  EXPECT_NEAR(vd.yaw_rate_rps, -0.5f, 1e-6f);
  EXPECT_EQ(vd.seq, 65535);
  EXPECT_EQ(vd.timeout_ms, 250);
  EXPECT_TRUE(vd.hold);
  v.timeout_ms = 9999;
  EXPECT_FALSE(fits(v));
  ASSERT_EQ(decode(encode(v, 1, drive_node_of(1)), vd), Status::kOk);
  EXPECT_EQ(vd.timeout_ms, 2550);

  WheelOdometry w{-0.75f, 0.125f, 60000, 255, kWheelSlip};
  WheelOdometry wd;
  ASSERT_EQ(decode(encode(w, drive_node_of(1), 1), wd), Status::kOk);
  EXPECT_NEAR(wd.forward_mps, -0.75f, 1e-6f);
  EXPECT_NEAR(wd.yaw_rate_rps, 0.125f, 1e-6f);
  EXPECT_EQ(wd.stamp_ms, 60000);
  EXPECT_EQ(wd.seq, 255);
  EXPECT_EQ(wd.flags, kWheelSlip);

  DriveStatus s{DriveState::kFault, kFaultOvertemperature | kFaultEncoder, 4321, 24100};
  DriveStatus sd;
  ASSERT_EQ(decode(encode(s, drive_node_of(1), 1), sd), Status::kOk);
  EXPECT_EQ(sd.state, DriveState::kFault);
  EXPECT_EQ(sd.fault_flags, s.fault_flags);
  EXPECT_EQ(sd.last_cmd_seq, 4321);
  EXPECT_EQ(sd.supply_mv, 24100);
}

TEST(Messages, DecodeRejectsWrongTypeVersionLengthAndFrameKind) {
  Heartbeat h;
  h.session = 1;
  can::Frame f = encode(h, 1, 0);
  OdometryPose o;
  EXPECT_EQ(decode(f, o), Status::kUnsupported);
  Heartbeat d;
  can::Frame g = f;
  g.can_id = (make_id(Priority::kStatus, 2, MsgType::kHeartbeat, 0, 1)) | CAN_EFF_FLAG;
  EXPECT_EQ(decode(g, d), Status::kBadVersion);
  for (uint8_t len = 0; len <= 64; ++len) {
    g = f;
    g.len = len;
    if (len != 8) {
      EXPECT_EQ(decode(g, d), Status::kMalformed) << int(len);
    }
  }
  g = f;
  g.can_id &= ~CAN_EFF_FLAG;  // an 11-bit frame is never ours
  EXPECT_EQ(decode(g, d), Status::kMalformed);
  g = f;
  g.can_id |= CAN_RTR_FLAG;
  EXPECT_EQ(decode(g, d), Status::kMalformed);
  g = f;
  g.can_id |= CAN_ERR_FLAG;
  EXPECT_EQ(decode(g, d), Status::kMalformed);
  g = f;
  g.flags = CANFD_FDF;  // an FD frame of 8 bytes carries the same message
  EXPECT_EQ(decode(g, d), Status::kOk);
}

TEST(Messages, DecodeRejectsBadEnumsAndReservedBits) {
  Heartbeat h;
  h.session = 5;
  can::Frame f = encode(h, 1, 0);
  Heartbeat hd;
  f.data[0] = 0x08;  // state 8 does not exist
  EXPECT_EQ(decode(f, hd), Status::kMalformed);
  f = encode(h, 1, 0);
  f.data[2] = f.data[3] = 0;  // session 0 is not a boot id
  EXPECT_EQ(decode(f, hd), Status::kMalformed);

  ControlCommand c{Command::kStart, 0, 1};
  ControlCommand cd;
  for (uint8_t cmd : {0, 6, 255}) {
    f = encode(c, 0, 1);
    f.data[0] = cmd;
    EXPECT_EQ(decode(f, cd), Status::kMalformed);
  }
  for (int byte : {1, 6, 7}) {
    f = encode(c, 0, 1);
    f.data[byte] = 1;
    EXPECT_EQ(decode(f, cd), Status::kMalformed) << byte;
  }
  VelocityCommand v;
  VelocityCommand vd;
  f = encode(v, 1, 0x41);
  f.data[7] = 0x02;
  EXPECT_EQ(decode(f, vd), Status::kMalformed);
  WheelOdometry w;
  WheelOdometry wd;
  f = encode(w, 0x41, 1);
  f.data[7] = 0x04;
  EXPECT_EQ(decode(f, wd), Status::kMalformed);
  DriveStatus s;
  DriveStatus sd;
  f = encode(s, 0x41, 1);
  f.data[0] = kDriveStateCount;
  EXPECT_EQ(decode(f, sd), Status::kMalformed);
  f = encode(s, 0x41, 1);
  f.data[3] = 0x80;  // fault bit 15 is reserved
  EXPECT_EQ(decode(f, sd), Status::kMalformed);
  Ack a;
  Ack ad;
  f = encode(a, 1, 0);
  f.data[1] = 200;  // not a Status
  EXPECT_EQ(decode(f, ad), Status::kMalformed);
  OdometryPose o;
  OdometryPose od;
  f = encode(o, 1, 0);
  f.data[5] = static_cast<uint8_t>((f.data[5] & 0x0F) | 0x00);
  f.data[6] = static_cast<uint8_t>((f.data[6] & 0xF0) | 0x08);  // z = -128
  EXPECT_EQ(decode(f, od), Status::kMalformed);
}

TEST(Messages, DecodeNeverCrashesOnRandomFrames) {
  std::mt19937 rng(11);
  int ok = 0;
  for (int i = 0; i < 20000; ++i) {
    can::Frame f{};
    const MsgType types[] = {MsgType::kHeartbeat, MsgType::kOdometryPose, MsgType::kAck,
                             MsgType::kControlCommand, MsgType::kVelocityCommand, MsgType::kWheelOdometry,
                             MsgType::kDriveStatus, MsgType::kAttitude, MsgType::kIsoTpPhysical,
                             MsgType::kKeyframeAck, static_cast<MsgType>(rng())};
    f.can_id = make_id(static_cast<Priority>(rng() % 8), static_cast<uint8_t>(rng() % 4), types[rng() % 11],
                       static_cast<NodeId>(rng()), static_cast<NodeId>(rng())) |
               CAN_EFF_FLAG;
    f.len = (rng() % 4 == 0) ? static_cast<uint8_t>(rng() % 65) : 8;
    for (auto& b : f.data) b = static_cast<uint8_t>(rng());
    Heartbeat a;
    OdometryPose b;
    Ack c;
    ControlCommand d;
    VelocityCommand e;
    WheelOdometry g;
    DriveStatus h;
    Attitude att;
    KeyframeAck ka;
    ok += decode(f, att) == Status::kOk;
    ok += decode(f, ka) == Status::kOk;
    ok += decode(f, a) == Status::kOk;
    ok += decode(f, b) == Status::kOk;
    ok += decode(f, c) == Status::kOk;
    ok += decode(f, d) == Status::kOk;
    ok += decode(f, e) == Status::kOk;
    ok += decode(f, g) == Status::kOk;
    ok += decode(f, h) == Status::kOk;
    char text[96];
    const size_t n = describe_frame(f, text, sizeof text);
    ASSERT_LT(n, sizeof text);
    ASSERT_EQ(std::strlen(text), n);
  }
  EXPECT_GT(ok, 0);  // some random frames are valid messages, most are not
}

TEST(Messages, DescribeNamesIsoTpAndUnknownFrames) {
  const uint8_t ff[8] = {0x1B, 0xF4, 1, 2, 3, 4, 5, 6};
  EXPECT_EQ(describe(can::make_frame(isotp_id(0, 1), ff, 8, false)), "IsoTp 1->0 FF len=3060");
  const uint8_t fc[3] = {0x30, 0x08, 0xF1};
  EXPECT_EQ(describe(can::make_frame(isotp_id(1, 0), fc, 3, false)), "IsoTp 0->1 FC CTS bs=8 stmin=0xF1");
  const uint8_t cf[8] = {0x25};
  EXPECT_EQ(describe(can::make_frame(isotp_id(1, 0), cf, 8, false)), "IsoTp 0->1 CF sn=5");
  EXPECT_EQ(describe(can::make_frame(make_id(Priority::kLowest, 0, static_cast<MsgType>(0x77), 1, 2), ff, 8, false)),
            "unknown type 0x77 2->1");
  Heartbeat h;
  can::Frame bad = encode(h, 1, 0);  // session 0
  EXPECT_EQ(describe(bad), "Heartbeat 1->0 malformed (malformed)");
  char tiny[6];
  EXPECT_EQ(describe_frame(bad, tiny, sizeof tiny), 5u);
  EXPECT_STREQ(tiny, "Heart");
}


// Attitude: the drive's IMU. Round trip at the wire resolution, saturation to the valid ranges (so every
// encoded frame decodes), every code re-encodes to itself, and out-of-range codes are malformed.
TEST(Messages, AttitudeRoundTripAndRanges) {
  Attitude a{0.0523f, -0.2617f, -0.0123f, 65535};
  ASSERT_TRUE(fits(a));
  Attitude d;
  const can::Frame f = encode(a, drive_node_of(3), 3);
  EXPECT_EQ(parse_id(can::raw_id(f)).type, MsgType::kAttitude);
  EXPECT_EQ(parse_id(can::raw_id(f)).priority, Priority::kDrive);
  ASSERT_EQ(decode(f, d), Status::kOk);
  EXPECT_NEAR(d.roll_rad, 0.0523f, 5.1e-5f);
  EXPECT_NEAR(d.pitch_rad, -0.2617f, 5.1e-5f);
  EXPECT_NEAR(d.yaw_rate_rps, -0.0123f, 5.1e-5f);
  EXPECT_EQ(d.stamp_ms, 65535);

  // Beyond the physical ranges: saturated, and the frame still decodes.
  Attitude big{4.0f, -2.0f, 9.0f, 0};
  EXPECT_FALSE(fits(big));
  ASSERT_EQ(decode(encode(big, 0x41, 1), d), Status::kOk);
  EXPECT_NEAR(d.roll_rad, 3.1416f, 1e-4f);
  EXPECT_NEAR(d.pitch_rad, -1.5708f, 1e-4f);
  EXPECT_NEAR(d.yaw_rate_rps, 3.2767f, 1e-4f);
  Attitude nan{std::nanf(""), std::nanf(""), std::nanf(""), 7};
  EXPECT_FALSE(fits(nan));
  ASSERT_EQ(decode(encode(nan, 0x41, 1), d), Status::kOk);
  EXPECT_EQ(d.roll_rad, 0.0f);
  EXPECT_EQ(d.pitch_rad, 0.0f);

  // Every pitch code decodes and re-encodes to the same bytes (the decoder's floats quantize back).
  for (int32_t code = -kAttitudePitchCodeMax; code <= kAttitudePitchCodeMax; ++code) {
    Attitude m;
    m.pitch_rad = static_cast<float>(code) * 1e-4f;
    m.roll_rad = static_cast<float>(2 * code) * 1e-4f;
    const can::Frame g = encode(m, 0x41, 1);
    ASSERT_EQ(decode(g, d), Status::kOk) << code;
    const can::Frame h = encode(d, 0x41, 1);
    ASSERT_EQ(std::memcmp(g.data, h.data, 8), 0) << code;
  }
}

TEST(Messages, AttitudeRejectsMalformedFrames) {
  Attitude d;
  can::Frame f = encode(Attitude{}, 0x41, 1);
  auto put16 = [&f](int byte, int16_t v) { std::memcpy(f.data + byte, &v, 2); };
  put16(0, 31417);  // roll beyond pi
  EXPECT_EQ(decode(f, d), Status::kMalformed);
  put16(0, -32768);
  EXPECT_EQ(decode(f, d), Status::kMalformed);
  put16(0, -31416);
  EXPECT_EQ(decode(f, d), Status::kOk);
  put16(2, 15709);  // pitch beyond pi/2
  EXPECT_EQ(decode(f, d), Status::kMalformed);
  put16(2, -15709);
  EXPECT_EQ(decode(f, d), Status::kMalformed);
  put16(2, 15708);
  EXPECT_EQ(decode(f, d), Status::kOk);
  expect_length_version_and_type_checked<Attitude, WheelOdometry>(encode(Attitude{}, 0x41, 1));
  char text[128];
  describe_frame(encode(Attitude{0.1f, -0.2f, 0.05f, 42}, 0x41, 1), text, sizeof text);
  EXPECT_STREQ(text, "Attitude 65->1 roll=0.1000 pitch=-0.2000 yaw_rate=0.0500 stamp_ms=42");
  put16(2, 32767);
  describe_frame(f, text, sizeof text);
  EXPECT_STREQ(text, "Attitude 65->1 malformed (malformed)");
}

// KeyframeAck (session 5): the server's per-keyframe chunk bitmap. Every field round-trips exactly,
// reserved bits and session 0 are malformed, and describe names it.
TEST(Messages, KeyframeAckRoundTripAndChecks) {
  const KeyframeAck a{0xBEEF, 0xFEDCBA98u, 0xA5, 31};
  can::Frame f = encode(a, kServerNode, 3);
  EXPECT_EQ(can::raw_id(f), 0x0D130300u);  // priority 3, version 1, type 0x13, 0 -> 3
  KeyframeAck d;
  ASSERT_EQ(decode(f, d), Status::kOk);
  EXPECT_EQ(d.session, 0xBEEF);
  EXPECT_EQ(d.keyframe_id, 0xFEDCBA98u);
  EXPECT_EQ(d.done, 0xA5);
  EXPECT_EQ(d.window, 31);
  char text[128];
  describe_frame(f, text, sizeof text);
  EXPECT_STREQ(text, "KeyframeAck 0->3 session=48879 keyframe=4275878552 window=31 done=0xa5");
  can::Frame reserved = f;
  reserved.data[7] |= 0x20;  // bit 61
  EXPECT_EQ(decode(reserved, d), Status::kMalformed);
  can::Frame no_session = encode(KeyframeAck{0, 1, 1, 0}, kServerNode, 3);
  EXPECT_EQ(decode(no_session, d), Status::kMalformed);
  expect_length_version_and_type_checked<KeyframeAck, Ack>(f);
}

// PathEvent (session 6): an agent's "this path is blocked" report. Every field round-trips, unknown
// events, session 0, bad length and version are refused, and describe names it.
TEST(Messages, PathEventRoundTripAndChecks) {
  const PathEvent e{0xDEADBEEFu, PathEventKind::kBlocked, kReasonObstacle | kReasonStall, 3, 0x1234};
  can::Frame f = encode(e, 5, kServerNode);
  EXPECT_EQ(can::raw_id(f), 0x0D140005u);  // priority 3, version 1, type 0x14, 5 -> 0
  PathEvent d;
  ASSERT_EQ(decode(f, d), Status::kOk);
  EXPECT_EQ(d.sequence, 0xDEADBEEFu);
  EXPECT_EQ(d.event, PathEventKind::kBlocked);
  EXPECT_EQ(d.reasons, kReasonObstacle | kReasonStall);
  EXPECT_EQ(d.backoffs, 3);
  EXPECT_EQ(d.session, 0x1234);
  char text[128];
  describe_frame(f, text, sizeof text);
  EXPECT_STREQ(text, "PathEvent 5->0 event=blocked path=3735928559 reasons=0x3 backoffs=3 session=4660");
  for (uint8_t ev : {0, 2, 15}) {
    can::Frame bad = f;
    bad.data[4] = static_cast<uint8_t>((bad.data[4] & 0xF0) | ev);
    EXPECT_EQ(decode(bad, d), Status::kMalformed) << int(ev);
  }
  EXPECT_EQ(decode(encode(PathEvent{1, PathEventKind::kBlocked, 0, 0, 0}, 5, kServerNode), d), Status::kMalformed);
  expect_length_version_and_type_checked<PathEvent, Ack>(f);
  EXPECT_STREQ(message_name(MsgType::kPathEvent), "PathEvent");
  // Random payloads under its identifier: refused or decoded to what encodes back to the same bytes.
  std::mt19937 rng(6);
  int ok = 0;
  for (int i = 0; i < 5000; ++i) {
    can::Frame r = f;
    for (auto& b : r.data) b = static_cast<uint8_t>(rng());
    if (decode(r, d) != Status::kOk) continue;
    ++ok;
    const can::Frame back = encode(d, 5, kServerNode);
    EXPECT_EQ(0, std::memcmp(back.data, r.data, 8));
  }
  EXPECT_GT(ok, 0);
  EXPECT_LT(ok, 5000);
}

}  // namespace
}  // namespace muitare::protocol
