// muitare-agent's SplitPort: the drive node's stall flags (WheelOdometry kWheelStalled, DriveStatus
// kFaultMotorStall) reach drive_stalled(), which the agent feeds to Agent::on_drive_stall; frames of other
// nodes and malformed frames change nothing; everything else passes to the core.
#include <gtest/gtest.h>

#include <deque>

#include "firmware/linux/split_port.hpp"

namespace muitare::firmware::linux_agent {
namespace {

// A port that hands out queued frames.
struct QueuePort : can::Port {
  std::deque<can::Frame> rx;
  can::PortCounters c;
  can::SendResult send(const can::Frame&, TimeUs) override { return can::SendResult::kSent; }
  can::ReceiveResult receive(can::Frame& out, TimeUs* ts) override {
    if (rx.empty()) return can::ReceiveResult::kEmpty;
    out = rx.front();
    rx.pop_front();
    if (ts) *ts = 0;
    return can::ReceiveResult::kFrame;
  }
  const can::PortCounters& counters() const override { return c; }
};

constexpr uint8_t kAgent = 2;

can::Frame wheel(uint8_t seq, uint8_t flags, uint8_t from = protocol::drive_node_of(kAgent)) {
  protocol::WheelOdometry m;
  m.forward_mps = 0.5f;
  m.stamp_ms = static_cast<uint16_t>(20 * seq);
  m.seq = seq;
  m.flags = flags;
  return protocol::encode(m, from, kAgent);
}

can::Frame status(uint16_t faults) {
  protocol::DriveStatus s;
  s.state = protocol::DriveState::kRunning;
  s.fault_flags = faults;
  return protocol::encode(s, protocol::drive_node_of(kAgent), kAgent);
}

// Receives until the inner port is empty; returns the frames that went to the core.
int drain(SplitPort& split) {
  int n = 0;
  can::Frame f;
  while (split.receive(f, nullptr) == can::ReceiveResult::kFrame) ++n;
  return n;
}

TEST(SplitPort, DriveStallFlagsReachDriveStalled) {
  QueuePort inner;
  SplitPort split(inner, kAgent);
  EXPECT_FALSE(split.drive_stalled());
  inner.rx.push_back(wheel(1, 0));
  EXPECT_EQ(drain(split), 0) << "the drive's frames do not go to the core";
  EXPECT_FALSE(split.drive_stalled());
  inner.rx.push_back(wheel(2, protocol::kWheelStalled));
  drain(split);
  EXPECT_TRUE(split.drive_stalled()) << "WheelOdometry kWheelStalled";
  inner.rx.push_back(wheel(3, protocol::kWheelSlip));
  drain(split);
  EXPECT_FALSE(split.drive_stalled()) << "cleared by the next odometry; slip is no stall";
  inner.rx.push_back(status(protocol::kFaultMotorStall));
  drain(split);
  EXPECT_TRUE(split.drive_stalled()) << "DriveStatus kFaultMotorStall";
  inner.rx.push_back(wheel(4, 0));
  drain(split);
  EXPECT_TRUE(split.drive_stalled()) << "held while the status still says so";
  inner.rx.push_back(status(0));
  drain(split);
  EXPECT_FALSE(split.drive_stalled());
}

TEST(SplitPort, OtherNodesAndMalformedFramesChangeNothing) {
  QueuePort inner;
  SplitPort split(inner, kAgent);
  // Another agent's drive says stalled: for that agent, passed on to the core (which ignores it), not ours.
  inner.rx.push_back(wheel(1, protocol::kWheelStalled, protocol::drive_node_of(kAgent + 1)));
  EXPECT_EQ(drain(split), 1);
  EXPECT_FALSE(split.drive_stalled());
  // Our drive's frames, cut short: counted, not used.
  can::Frame short_wheel = wheel(2, protocol::kWheelStalled);
  short_wheel.len = 2;
  can::Frame short_status = status(protocol::kFaultMotorStall);
  short_status.len = 1;
  inner.rx.push_back(short_wheel);
  inner.rx.push_back(short_status);
  drain(split);
  EXPECT_FALSE(split.drive_stalled());
  EXPECT_EQ(split.drive_malformed(), 2u);
}

}  // namespace
}  // namespace muitare::firmware::linux_agent
