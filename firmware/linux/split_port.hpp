// Splits one bus port between the agent core and the drive node's messages: receive() hands the
// core every frame except WheelOdometry / Attitude / DriveStatus from this agent's drive controller,
// which go to the 3D drive odometry (firmware/core/drive/drive_odometry.hpp), the drive state and its
// stall flags instead. Sends pass straight through.
#pragma once

#include "firmware/core/drive/drive_odometry.hpp"
#include "shared/can/can_port.hpp"
#include "shared/protocol/ids.hpp"
#include "shared/protocol/messages.hpp"

namespace muitare::firmware::linux_agent {

class SplitPort : public can::Port {
 public:
  SplitPort(can::Port& inner, uint8_t agent) : inner_(inner), agent_(agent), drive_(protocol::drive_node_of(agent)) {}

  can::SendResult send(const can::Frame& f, TimeUs deadline) override { return inner_.send(f, deadline); }
  can::ReceiveResult receive(can::Frame& out, TimeUs* ts) override {
    for (;;) {
      const can::ReceiveResult r = inner_.receive(out, ts);
      if (r != can::ReceiveResult::kFrame) return r;
      protocol::CanId id;
      if (protocol::decode_id(out, id) != Status::kOk || id.src != drive_ || id.dst != agent_) return r;
      if (id.type == protocol::MsgType::kWheelOdometry) {
        protocol::WheelOdometry m;
        if (protocol::decode(out, m) != Status::kOk) {
          ++drive_malformed_;
        } else {
          wheel_stalled_ = (m.flags & protocol::kWheelStalled) != 0;
          if (odometry_.add(m)) odometry_fresh_ = true;
        }
        continue;
      }
      if (id.type == protocol::MsgType::kAttitude) {
        protocol::Attitude m;
        if (protocol::decode(out, m) == Status::kOk) odometry_.add(m);
        else ++drive_malformed_;
        continue;
      }
      if (id.type == protocol::MsgType::kDriveStatus) {
        protocol::DriveStatus s;
        if (protocol::decode(out, s) == Status::kOk) drive_status_ = s;
        else ++drive_malformed_;
        continue;
      }
      return r;
    }
  }
  const can::PortCounters& counters() const override { return inner_.counters(); }

  // The integrated pose, once per new odometry (false when nothing new arrived).
  bool take_odometry(Pose3f& T_A_B) {
    if (!odometry_fresh_) return false;
    odometry_fresh_ = false;
    T_A_B = odometry_.T_A_B();
    return true;
  }
  const protocol::DriveStatus& drive_status() const { return drive_status_; }
  // The drive says a motor stalls: its latest WheelOdometry carries kWheelStalled or its latest DriveStatus
  // kFaultMotorStall (fed to Agent::on_drive_stall; malformed frames change nothing).
  bool drive_stalled() const {
    return wheel_stalled_ || (drive_status_.fault_flags & protocol::kFaultMotorStall) != 0;
  }
  const DriveOdometry& odometry() const { return odometry_; }
  // Frames from our drive of its three types that did not decode (what decoded but was not used is in
  // odometry().counters()).
  uint32_t drive_malformed() const { return drive_malformed_; }

 private:
  can::Port& inner_;
  uint8_t agent_;
  uint8_t drive_;
  DriveOdometry odometry_;
  bool odometry_fresh_ = false;
  bool wheel_stalled_ = false;
  uint32_t drive_malformed_ = 0;
  protocol::DriveStatus drive_status_{};
};

}  // namespace muitare::firmware::linux_agent
