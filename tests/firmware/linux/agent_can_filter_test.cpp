// muitare-agent's acceptance filters (firmware/linux/agent_can_filter.hpp), checked with the CAN_RAW rule the
// userspace buses apply and the kernel applies on SocketCAN: the server's frames to this agent or to all and
// this agent's drive's frames pass, whatever their priority, version and type; everything else does not.
#include <gtest/gtest.h>

#include "firmware/linux/agent_can_filter.hpp"

namespace muitare::firmware::linux_agent {
namespace {

using protocol::make_id;
using protocol::MsgType;
using protocol::Priority;

bool passes(const bus::PortOptions& o, uint32_t id29, bool extended = true) {
  return bus::filters_accept(o.filters, o.filter_count, id29 | (extended ? CAN_EFF_FLAG : 0u));
}

TEST(AgentCanFilter, PassesTheServerAndTheOwnDriveOnly) {
  bus::PortOptions o;
  ASSERT_TRUE(add_agent_can_filters(o, 3));
  EXPECT_EQ(o.filter_count, 3);
  for (const Priority p : {Priority::kEmergency, Priority::kDrive, Priority::kBulk, Priority::kLowest}) {
    for (const MsgType t : {MsgType::kControlCommand, MsgType::kKeyframeAck, MsgType::kIsoTpPhysical, MsgType::kWheelOdometry}) {
      EXPECT_TRUE(passes(o, make_id(p, 1, t, 3, protocol::kServerNode)));
      EXPECT_TRUE(passes(o, make_id(p, 0, t, protocol::kBroadcast, protocol::kServerNode)));
      EXPECT_TRUE(passes(o, make_id(p, 2, t, 3, protocol::drive_node_of(3))));
      // Another agent's traffic, the own drive's frames to someone else, other drives, strangers.
      EXPECT_FALSE(passes(o, make_id(p, 0, t, 2, protocol::kServerNode)));
      EXPECT_FALSE(passes(o, make_id(p, 0, t, protocol::kServerNode, 2)));
      EXPECT_FALSE(passes(o, make_id(p, 0, t, protocol::kServerNode, 3)));  // its own frames (receive_own is off anyway)
      EXPECT_FALSE(passes(o, make_id(p, 0, t, 2, protocol::drive_node_of(3))));
      EXPECT_FALSE(passes(o, make_id(p, 0, t, 3, protocol::drive_node_of(2))));
      EXPECT_FALSE(passes(o, make_id(p, 0, t, 3, 0x7E)));
      EXPECT_FALSE(passes(o, make_id(p, 0, t, protocol::kBroadcast, 0x7E)));
    }
  }
  // An 11-bit frame whose low bits look like "server to agent 3" is not the protocol's: refused.
  EXPECT_FALSE(passes(o, 0x300u, false));
}

TEST(AgentCanFilter, TheMaskIsTheDestinationAndSourceFields) {
  EXPECT_EQ(addressed_id(0x12, 0x34), 0x1234u);
  EXPECT_EQ(addressed_id(protocol::kBroadcast, protocol::kServerNode), make_id(Priority::kEmergency, 0, MsgType{}, 0xFF, 0));
  EXPECT_EQ(kDstSrcMask, 0xFFFFu | CAN_EFF_FLAG);
}

TEST(AgentCanFilter, FullOptionsAreRefusedWithoutAPartialSet) {
  bus::PortOptions o;
  for (size_t k = 0; k + 2 < bus::PortOptions::kMaxFilters; ++k) ASSERT_TRUE(o.add_filter(0x100u + k, 0x7FFu));
  const uint8_t before = o.filter_count;
  EXPECT_FALSE(add_agent_can_filters(o, 1));
  EXPECT_EQ(o.filter_count, before);
}

}  // namespace
}  // namespace muitare::firmware::linux_agent
