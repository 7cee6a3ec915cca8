// What the server process logs and counts about agents, and the traffic meter in front of its port.
#include <gtest/gtest.h>

#include <deque>

#include "server/cli/agent_watch.hpp"
#include "server/cli/metered_port.hpp"
#include "server/report/merge_error.hpp"
#include "shared/protocol/messages.hpp"

namespace muitare::server::cli {
namespace {

protocol::Heartbeat beat(uint16_t session, uint8_t counter) {
  protocol::Heartbeat hb{};
  hb.session = session;
  hb.counter = counter;
  return hb;
}

TEST(AgentWatch, JoinRestartLossAndReturnAreLoggedOnce) {
  AgentRegistry reg(3.0);
  AgentWatch w;
  reg.on_heartbeat(1, beat(10, 0), 0.0);
  auto lines = w.update(reg, 0.0, 1000.0);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0], "agent 1 joined (session 10)");
  EXPECT_TRUE(w.update(reg, 0.1, 1000.1).empty()) << "nothing new";
  reg.on_heartbeat(1, beat(11, 0), 1.0);
  lines = w.update(reg, 1.0, 1001.0);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find("restarted (session 10 -> 11)"), std::string::npos) << lines[0];
  reg.update(5.0);
  lines = w.update(reg, 5.0, 1005.0);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find("agent 1 lost"), std::string::npos) << lines[0];
  reg.on_heartbeat(1, beat(11, 1), 6.0);
  lines = w.update(reg, 6.0, 1006.0);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find("agent 1 back"), std::string::npos) << lines[0];
  EXPECT_EQ(w.counters().joined, 1u);
  EXPECT_EQ(w.counters().rebooted, 1u);
  EXPECT_EQ(w.counters().lost, 1u);
  EXPECT_EQ(w.counters().returned, 1u);
  // Each session keeps the time it was first heard (its frame A_i is looked up at that time).
  ASSERT_EQ(w.sessions().size(), 2u);
  EXPECT_DOUBLE_EQ(w.sessions().at({1, 10}).first_heard_unix_s, 1000.0);
  EXPECT_DOUBLE_EQ(w.sessions().at({1, 11}).first_heard_unix_s, 1001.0);
}

// A port that hands out a fixed list of frames and records what is sent.
class ScriptedPort final : public can::Port {
 public:
  std::deque<can::Frame> rx;
  std::vector<can::Frame> tx;
  can::SendResult send(const can::Frame& f, TimeUs) override {
    tx.push_back(f);
    return can::SendResult::kSent;
  }
  can::ReceiveResult receive(can::Frame& out, TimeUs*) override {
    if (rx.empty()) return can::ReceiveResult::kEmpty;
    out = rx.front();
    rx.pop_front();
    return can::ReceiveResult::kFrame;
  }
  const can::PortCounters& counters() const override { return counters_; }

 private:
  can::PortCounters counters_{};
};

can::Frame catalog_frame(uint8_t src, uint8_t len) {
  can::Frame f{};
  f.can_id = protocol::make_id(protocol::Priority::kLowest, 0, protocol::MsgType::kHeartbeat, 0, src) | CAN_EFF_FLAG;
  f.len = len;
  return f;
}

TEST(MeteredPort, CountsBytesPerNodeStrangersAndBusTime) {
  ScriptedPort inner;
  inner.rx.push_back(catalog_frame(1, 8));
  inner.rx.push_back(catalog_frame(1, 8));
  inner.rx.push_back(catalog_frame(protocol::drive_node_of(1), 8));
  inner.rx.push_back(catalog_frame(0x7E, 4));  // a stranger
  can::Frame sff{};
  sff.can_id = 0x123;
  sff.len = 2;
  inner.rx.push_back(sff);
  MeteredPort m(inner, bus::BitRates{1000000, 5000000});
  can::Frame f;
  int n = 0;
  while (m.receive(f, nullptr) == can::ReceiveResult::kFrame) ++n;
  EXPECT_EQ(n, 5) << "every frame passes";
  EXPECT_EQ(m.send(catalog_frame(0, 8), 0), can::SendResult::kSent);
  EXPECT_EQ(inner.tx.size(), 1u);
  const auto& t = m.traffic();
  EXPECT_EQ(t.payload_bytes_from[1], 16u);
  EXPECT_EQ(t.payload_bytes_from[0], 8u);
  EXPECT_EQ(t.frames_unknown_node, 1u);
  EXPECT_EQ(t.frames_not_catalog, 1u);
  // Six frames of at most 67 + 64 + stuffing bits at 1 Mbit/s: between 6 x 47 us and 6 x 170 us.
  EXPECT_GT(t.bus_ns, 6u * 47000u);
  EXPECT_LT(t.bus_ns, 6u * 170000u);
}

TEST(MergeError, IdentityIsRightAndAFloorOffIsWrong) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(3, 4, 0);
  const auto same = merge_error(T, T);
  EXPECT_NEAR(same.trans_err_m, 0, 1e-12);
  EXPECT_FALSE(same.wrong);
  Eigen::Isometry3d off = T;
  off.translation().z() += 3.0;  // one floor up
  const auto e = merge_error(T, off);
  EXPECT_NEAR(e.trans_err_m, 3.0, 1e-9);
  EXPECT_TRUE(e.wrong);
  Eigen::Isometry3d turned = T;
  turned.linear() = Eigen::AngleAxisd(10 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const auto r = merge_error(T, turned);
  EXPECT_NEAR(r.rot_err_deg, 10.0, 1e-6);
  EXPECT_TRUE(r.wrong);
}

}  // namespace
}  // namespace muitare::server::cli
