// The drive controller node against constructed frames: commands -> target velocity, timeout -> stop,
// hold, clamping, malformed and foreign frames counted and ignored, WheelOdometry at 50 Hz whose
// integration (the agent's own integrator) reproduces the odometry it was built from, DriveStatus on
// change and at 10 Hz, stall and emergency stop.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "firmware/core/drive/drive_odometry.hpp"
#include "shared/protocol/messages.hpp"
#include "sim/hil/drive_bus.hpp"
#include "sim/hil/drive_node.hpp"

namespace muitare::sim::hil {
namespace {

using protocol::DriveState;

// Records what the node sends; can refuse sends.
class RecordingPort : public can::Port {
 public:
  can::SendResult send(const can::Frame& f, TimeUs) override {
    if (refuse) return can::SendResult::kNoSpace;
    sent.push_back(f);
    return can::SendResult::kSent;
  }
  can::ReceiveResult receive(can::Frame& out, TimeUs*) override {
    if (inbox.empty()) return can::ReceiveResult::kEmpty;
    out = inbox.front();
    inbox.erase(inbox.begin());
    return can::ReceiveResult::kFrame;
  }
  const can::PortCounters& counters() const override { return c; }

  template <class M>
  std::vector<M> taken(protocol::NodeId src) const {
    std::vector<M> out;
    for (const can::Frame& f : sent) {
      protocol::CanId id;
      M m;
      if (protocol::decode_id(f, id) == Status::kOk && id.type == M::kType && id.src == src &&
          protocol::decode(f, m) == Status::kOk)
        out.push_back(m);
    }
    return out;
  }
  std::vector<can::Frame> sent, inbox;
  bool refuse = false;
  can::PortCounters c;
};

constexpr protocol::NodeId kAgent = 3;
constexpr protocol::NodeId kDrive = protocol::drive_node_of(kAgent);

can::Frame command_frame(float v, float w, uint16_t timeout_ms = 100, bool hold = false, uint16_t seq = 1,
                         protocol::NodeId src = kAgent) {
  protocol::VelocityCommand m;
  m.forward_mps = v;
  m.yaw_rate_rps = w;
  m.timeout_ms = timeout_ms;
  m.hold = hold;
  m.seq = seq;
  return protocol::encode(m, src, kDrive);
}

DriveNodeConfig config() {
  DriveNodeConfig c;
  c.agent = kAgent;
  return c;
}

TEST(DriveNode, StartsDisabledAndPublishesStatusAndOdometryAtOnce) {
  RecordingPort port;
  DriveNode node(port, config());
  EXPECT_EQ(node.node(), 0x43);
  node.step(0, OdometrySample{});
  EXPECT_EQ(node.state(), DriveState::kDisabled);
  const auto status = port.taken<protocol::DriveStatus>(kDrive);
  ASSERT_EQ(status.size(), 1u);
  EXPECT_EQ(status[0].state, DriveState::kDisabled);
  EXPECT_EQ(port.taken<protocol::WheelOdometry>(kDrive).size(), 1u);
  // Both addressed to the agent.
  for (const can::Frame& f : port.sent) EXPECT_EQ(protocol::parse_id(can::raw_id(f)).dst, kAgent);
  EXPECT_FLOAT_EQ(node.target().forward_mps, 0.0f);
}

TEST(DriveNode, CommandDrivesThenTimeoutStops) {
  RecordingPort port;
  DriveNode node(port, config());
  node.step(0, {});
  ASSERT_TRUE(node.on_frame(command_frame(1.2f, -0.4f, 100, false, 7), 10'000));
  EXPECT_EQ(node.state(), DriveState::kRunning);
  EXPECT_NEAR(node.target().forward_mps, 1.2f, 1e-3);
  EXPECT_NEAR(node.target().yaw_rate_rps, -0.4f, 1e-3);
  node.step(10'000, {});
  auto status = port.taken<protocol::DriveStatus>(kDrive);
  ASSERT_EQ(status.size(), 2u);  // the change to running went out at once
  EXPECT_EQ(status.back().state, DriveState::kRunning);
  EXPECT_EQ(status.back().last_cmd_seq, 7);
  // Still running just before the 100 ms timeout, stopped at it.
  node.step(109'000, {});
  EXPECT_EQ(node.state(), DriveState::kRunning);
  node.step(110'000, {});
  EXPECT_EQ(node.state(), DriveState::kCommandTimeout);
  EXPECT_FLOAT_EQ(node.target().forward_mps, 0.0f);
  EXPECT_FLOAT_EQ(node.target().yaw_rate_rps, 0.0f);
  EXPECT_EQ(node.counters().timeouts, 1u);
  status = port.taken<protocol::DriveStatus>(kDrive);
  EXPECT_EQ(status.back().state, DriveState::kCommandTimeout);
  // A fresh command resumes.
  node.on_frame(command_frame(0.5f, 0, 100, false, 8), 200'000);
  EXPECT_EQ(node.state(), DriveState::kRunning);
  EXPECT_NEAR(node.target().forward_mps, 0.5f, 1e-3);
}

TEST(DriveNode, ZeroTimeoutMeansTheDrivesDefault) {
  RecordingPort port;
  DriveNode node(port, config());  // default 200 ms
  node.on_frame(command_frame(1, 0, 0), 0);
  node.step(190'000, {});
  EXPECT_EQ(node.state(), DriveState::kRunning);
  node.step(200'000, {});
  EXPECT_EQ(node.state(), DriveState::kCommandTimeout);
}

TEST(DriveNode, HoldBrakes) {
  RecordingPort port;
  DriveNode node(port, config());
  node.on_frame(command_frame(2, 1, 100, true), 0);
  EXPECT_EQ(node.state(), DriveState::kHolding);
  EXPECT_FLOAT_EQ(node.target().forward_mps, 0.0f);
  node.step(0, {});
  EXPECT_EQ(port.taken<protocol::DriveStatus>(kDrive).back().state, DriveState::kHolding);
}

TEST(DriveNode, HugeSpeedsAreClampedAndCountedNonFiniteRejected) {
  RecordingPort port;
  DriveNode node(port, config());
  node.on_frame(command_frame(30.0f, -20.0f), 0);  // the wire carries up to 32.767
  EXPECT_FLOAT_EQ(node.target().forward_mps, 3.0f);
  EXPECT_FLOAT_EQ(node.target().yaw_rate_rps, -1.5f);
  EXPECT_EQ(node.counters().commands_clamped, 1u);
  protocol::VelocityCommand nan;
  nan.forward_mps = std::nanf("");
  nan.timeout_ms = 100;
  node.apply(nan, 1000);
  protocol::VelocityCommand inf;
  inf.yaw_rate_rps = INFINITY;
  node.apply(inf, 1000);
  EXPECT_EQ(node.counters().commands_rejected, 2u);
  EXPECT_FLOAT_EQ(node.target().forward_mps, 3.0f);  // the last good command stands
  EXPECT_NE(node.faults() & protocol::kFaultCommandInvalid, 0);
}

TEST(DriveNode, MalformedCommandsAreCountedIgnoredAndReported) {
  RecordingPort port;
  DriveNode node(port, config());
  node.on_frame(command_frame(1, 0), 0);
  node.step(0, {});
  can::Frame short_frame = command_frame(2, 0);
  short_frame.len = 5;
  can::Frame bad_version = command_frame(2, 0);
  bad_version.can_id = (bad_version.can_id & ~(0x3u << 24)) | (2u << 24);
  can::Frame reserved = command_frame(2, 0);
  reserved.data[7] |= 0x80;  // reserved flag bits
  can::Frame fd_long = command_frame(2, 0);
  fd_long.len = 64;
  fd_long.flags = CANFD_FDF;
  for (const can::Frame& f : {short_frame, bad_version, reserved, fd_long}) EXPECT_TRUE(node.on_frame(f, 1000));
  EXPECT_EQ(node.counters().commands_malformed, 4u);
  EXPECT_EQ(node.counters().commands_applied, 1u);
  EXPECT_NEAR(node.target().forward_mps, 1.0f, 1e-3);
  node.step(10'000, {});
  const auto status = port.taken<protocol::DriveStatus>(kDrive);
  EXPECT_NE(status.back().fault_flags & protocol::kFaultCommandInvalid, 0);
  // The next good command clears the fault.
  node.on_frame(command_frame(1, 0), 20'000);
  EXPECT_EQ(node.faults() & protocol::kFaultCommandInvalid, 0);
}

TEST(DriveNode, ForeignFramesAreCountedNotObeyed) {
  RecordingPort port;
  DriveNode node(port, config());
  // A command for this drive from another agent.
  EXPECT_TRUE(node.on_frame(command_frame(1, 0, 100, false, 1, /*src=*/9), 0));
  EXPECT_EQ(node.counters().commands_rejected, 1u);
  EXPECT_EQ(node.state(), DriveState::kDisabled);
  // A heartbeat addressed to the drive: not something a drive takes.
  protocol::Heartbeat hb;
  hb.session = 1;
  EXPECT_TRUE(node.on_frame(protocol::encode(hb, kAgent, kDrive), 0));
  EXPECT_EQ(node.counters().frames_unknown, 1u);
  // A command for another drive, an 11-bit frame, an error frame: not for this node at all.
  protocol::VelocityCommand m;
  m.forward_mps = 1;
  EXPECT_FALSE(node.on_frame(protocol::encode(m, 4, protocol::drive_node_of(4)), 0));
  can::Frame sff{};
  sff.can_id = 0x123;
  sff.len = 8;
  EXPECT_FALSE(node.on_frame(sff, 0));
  can::Frame err{};
  err.can_id = CAN_ERR_FLAG | CAN_EFF_FLAG | 0x43;
  EXPECT_FALSE(node.on_frame(err, 0));
  EXPECT_EQ(node.state(), DriveState::kDisabled);
  EXPECT_EQ(node.counters().commands_applied, 0u);
}

TEST(DriveNode, WheelOdometryAt50HzAndStatusAt10Hz) {
  RecordingPort port;
  DriveNode node(port, config());
  for (TimeUs t = 0; t < 1'000'000; t += 10'000) node.step(t, {});  // 1 s of 10 ms physics steps
  const auto odo = port.taken<protocol::WheelOdometry>(kDrive);
  ASSERT_EQ(odo.size(), 50u);
  for (size_t i = 1; i < odo.size(); ++i) {
    EXPECT_EQ(static_cast<uint16_t>(odo[i].stamp_ms - odo[i - 1].stamp_ms), 20);
    EXPECT_EQ(static_cast<uint8_t>(odo[i].seq - odo[i - 1].seq), 1);
  }
  EXPECT_EQ(port.taken<protocol::DriveStatus>(kDrive).size(), 10u);
  EXPECT_EQ(node.counters().odometry_sent, 50u);
}

TEST(DriveNode, OdometryStampsWrapAtTheDriveClock) {
  RecordingPort port;
  DriveNode node(port, config());
  node.step(65'520'000, {});
  node.step(65'540'000, {});
  const auto odo = port.taken<protocol::WheelOdometry>(kDrive);
  ASSERT_EQ(odo.size(), 2u);
  EXPECT_EQ(odo[0].stamp_ms, 65520);
  EXPECT_EQ(odo[1].stamp_ms, 4);  // 65540 mod 65536
}

// The velocities published from an odometry track are exactly what the agent's integrator needs to
// reproduce that track (up to the wire's 1 mm/s resolution).
TEST(DriveNode, IntegratedWheelOdometryReproducesTheOdometryTrack) {
  RecordingPort port;
  DriveNode node(port, config());
  firmware::DriveOdometry integrator;  // never given an attitude: planar
  OdometrySample o;
  o.x = 1.0;
  o.y = -2.0;
  o.yaw = 0.3;
  const OdometrySample start = o;
  OdometrySample at_last = o;  // the pose passed with the last step
  for (TimeUs t = 0; t <= 20'000'000; t += 10'000) {
    node.step(t, o);
    at_last = o;
    // A drifting arc: about 1.1 m/s, turning at up to 0.35 rad/s.
    const double dt = 0.01, v = 1.1 + 0.2 * std::sin(t * 1e-6), w = 0.35 * std::cos(0.3 * t * 1e-6);
    o.x += v * dt * std::cos(o.yaw + 0.5 * w * dt);
    o.y += v * dt * std::sin(o.yaw + 0.5 * w * dt);
    o.yaw = std::remainder(o.yaw + w * dt, 2 * M_PI);
  }
  for (const auto& m : port.taken<protocol::WheelOdometry>(kDrive)) integrator.add(m);
  // The integrator's frame starts at the first sample: compare the motion relative to it.
  const Pose2f p = integrator.planar();
  const OdometrySample at20 = at_last;
  const double c = std::cos(-start.yaw), s = std::sin(-start.yaw);
  const double rx = c * (at20.x - start.x) - s * (at20.y - start.y);
  const double ry = s * (at20.x - start.x) + c * (at20.y - start.y);
  EXPECT_NEAR(p.x, rx, 0.05);  // 22 m driven
  EXPECT_NEAR(p.y, ry, 0.05);
  EXPECT_NEAR(std::remainder(p.yaw - (at20.yaw - start.yaw), 2 * M_PI), 0.0, 2e-3);
  EXPECT_GT(std::hypot(rx, ry), 10.0);
}

TEST(DriveNode, StallWhenCommandedButNotMoving) {
  RecordingPort port;
  DriveNode node(port, config());
  OdometrySample blocked;
  blocked.true_speed_mps = 0.0;
  TimeUs t = 0;
  for (; t <= 400'000; t += 10'000) {
    node.on_frame(command_frame(1, 0), t);
    node.step(t, blocked);
  }
  EXPECT_EQ(node.faults() & protocol::kFaultMotorStall, 0) << "not yet: 0.5 s";
  for (; t <= 700'000; t += 10'000) {
    node.on_frame(command_frame(1, 0), t);
    node.step(t, blocked);
  }
  EXPECT_NE(node.faults() & protocol::kFaultMotorStall, 0);
  EXPECT_EQ(node.counters().stalls, 1u);
  EXPECT_EQ(node.state(), DriveState::kRunning) << "still obeys (the agent may back away)";
  EXPECT_NE(port.taken<protocol::WheelOdometry>(kDrive).back().flags & protocol::kWheelStalled, 0);
  EXPECT_NE(port.taken<protocol::DriveStatus>(kDrive).back().fault_flags & protocol::kFaultMotorStall, 0);
  // Moving again clears it.
  OdometrySample moving;
  moving.true_speed_mps = 0.8;
  node.on_frame(command_frame(1, 0), t);
  node.step(t, moving);
  EXPECT_EQ(node.faults() & protocol::kFaultMotorStall, 0);
}

TEST(DriveNode, BroadcastEmergencyStopLatchesUntilCleared) {
  RecordingPort port;
  DriveNode node(port, config());
  node.on_frame(command_frame(1, 0), 0);
  protocol::ControlCommand stop;
  stop.command = protocol::Command::kEmergencyStop;
  EXPECT_TRUE(node.on_frame(protocol::encode(stop, protocol::kServerNode, protocol::kBroadcast), 1000));
  node.step(1000, {});
  EXPECT_EQ(node.state(), DriveState::kEmergencyStop);
  EXPECT_FLOAT_EQ(node.target().forward_mps, 0.0f);
  node.on_frame(command_frame(1, 0), 2000);  // ignored while latched
  node.step(2000, {});
  EXPECT_FLOAT_EQ(node.target().forward_mps, 0.0f);
  protocol::ControlCommand clear;
  clear.command = protocol::Command::kClearEmergencyStop;
  node.on_frame(protocol::encode(clear, protocol::kServerNode, protocol::kBroadcast), 3000);
  node.on_frame(command_frame(1, 0), 4000);
  node.step(4000, {});
  EXPECT_EQ(node.state(), DriveState::kRunning);
  EXPECT_NEAR(node.target().forward_mps, 1.0f, 1e-3);
  EXPECT_EQ(node.counters().emergency_stops, 1u);
}

TEST(DriveNode, RefusedSendsAreCounted) {
  RecordingPort port;
  port.refuse = true;
  DriveNode node(port, config());
  node.step(0, {});
  EXPECT_EQ(node.counters().tx_failures, 2u);  // status and odometry
  EXPECT_EQ(node.counters().odometry_sent, 0u);
}

TEST(DriveBus, RoutesToTheAddressedDriveAndCountsTheRest) {
  RecordingPort port;
  DriveBus bus(port, 3, DriveNodeConfig{});
  protocol::VelocityCommand m;
  m.forward_mps = 0.7f;
  m.timeout_ms = 100;
  port.inbox.push_back(protocol::encode(m, 2, protocol::drive_node_of(2)));  // robot 2
  port.inbox.push_back(protocol::encode(m, 5, protocol::drive_node_of(5)));  // no such robot
  protocol::Heartbeat hb;
  hb.session = 1;
  port.inbox.push_back(protocol::encode(hb, 1, protocol::kServerNode));  // agent -> server
  can::Frame sff{};
  sff.can_id = 0x7FF;
  port.inbox.push_back(sff);
  EXPECT_EQ(bus.poll(0, 100), 4u);
  EXPECT_NEAR(bus.drive(1).target().forward_mps, 0.7f, 1e-3);
  EXPECT_FLOAT_EQ(bus.drive(0).target().forward_mps, 0.0f);
  EXPECT_FLOAT_EQ(bus.drive(2).target().forward_mps, 0.0f);
  EXPECT_EQ(bus.counters().frames_rx, 4u);
  EXPECT_EQ(bus.counters().for_drives, 1u);
  EXPECT_EQ(bus.counters().other_traffic, 2u);
  EXPECT_EQ(bus.counters().not_protocol, 1u);
}

TEST(DriveBus, ReadsAreBoundedPerPoll) {
  RecordingPort port;
  DriveBus bus(port, 1, DriveNodeConfig{});
  can::Frame junk = protocol::encode(protocol::Heartbeat{}, 9, 0);
  for (int i = 0; i < 1000; ++i) port.inbox.push_back(junk);
  EXPECT_EQ(bus.poll(0, 256), 256u);
  EXPECT_EQ(bus.counters().budget_exhausted, 1u);
  EXPECT_EQ(port.inbox.size(), 744u);
}

}  // namespace
}  // namespace muitare::sim::hil
