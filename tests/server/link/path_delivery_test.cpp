// PathDelivery: the re-send / acknowledgement rules for an agent's current path, played step by step.
#include "server/link/path_delivery.hpp"

#include <gtest/gtest.h>

namespace muitare::server {
namespace {

// A new path is due at once, and only once while its acknowledgement may still come.
TEST(PathDelivery, ANewPathGoesOnceAndStopsWhenAcknowledged) {
  PathDelivery d;
  EXPECT_FALSE(d.due(0.0)) << "nothing to send yet";
  d.on_new();
  EXPECT_TRUE(d.due(0.0));
  d.on_sent(1, 0.0);
  EXPECT_FALSE(d.due(0.1)) << "inside the ack timeout";
  d.on_ack(1, Status::kOk);
  EXPECT_TRUE(d.acknowledged());
  EXPECT_FALSE(d.due(10.0)) << "acknowledged: never again";
  EXPECT_EQ(d.counters().acked, 1u);
  EXPECT_EQ(d.counters().resends, 0u);
}

// The path (or its ack) was lost: it goes again after the timeout, each copy with its own sequence
// number, at most max_resends times; an ack of any copy ends it.
TEST(PathDelivery, ALostPathIsResentBoundedAndAnyCopysAckEndsIt) {
  PathDeliveryConfig cfg;
  cfg.ack_timeout_s = 0.25;
  cfg.max_resends = 2;
  PathDelivery d(cfg);
  d.on_new();
  ASSERT_TRUE(d.due(0.0));
  d.on_sent(10, 0.0);
  EXPECT_FALSE(d.due(0.2));
  ASSERT_TRUE(d.due(0.3));
  EXPECT_TRUE(d.due(0.31)) << "owed until handed over (the transport was busy)";
  d.on_sent(11, 0.31);
  ASSERT_TRUE(d.due(0.6));
  d.on_sent(12, 0.6);
  EXPECT_FALSE(d.due(5.0)) << "two re-sends, then the next plan's path is the answer";
  EXPECT_EQ(d.counters().resends, 2u);
  EXPECT_EQ(*d.current(), 12u);
  d.on_ack(10, Status::kOk);  // the first copy's ack, late: still this path
  EXPECT_TRUE(d.acknowledged());
  EXPECT_EQ(d.counters().acked, 1u);
  d.on_ack(12, Status::kOk);
  EXPECT_EQ(d.counters().duplicate_acks, 1u);
}

// An ack of a superseded path says nothing about the current one (late, reordered or duplicated).
TEST(PathDelivery, AStaleAckDoesNotAcknowledgeTheCurrentPath) {
  PathDelivery d;
  d.on_new();
  d.due(0.0);
  d.on_sent(5, 0.0);
  d.on_new();  // the next plan, before 5 was acknowledged
  EXPECT_EQ(d.counters().unacknowledged, 1u);
  ASSERT_TRUE(d.due(1.0));
  d.on_sent(6, 1.0);
  d.on_ack(5, Status::kOk);
  EXPECT_FALSE(d.acknowledged());
  EXPECT_EQ(d.counters().stale_acks, 1u);
  d.on_ack(7, Status::kOk);  // from the future: not a copy we sent
  EXPECT_FALSE(d.acknowledged());
  EXPECT_EQ(d.counters().stale_acks, 2u);
  EXPECT_TRUE(d.due(1.3)) << "still unacknowledged: re-sent";
}

// A refusal (agent not running, other session, malformed) is an answer: re-sending would be refused too.
TEST(PathDelivery, ARefusalEndsTheResends) {
  PathDelivery d;
  d.on_new();
  d.due(0.0);
  d.on_sent(1, 0.0);
  d.on_ack(1, Status::kBusy);
  EXPECT_FALSE(d.due(1.0));
  EXPECT_EQ(d.counters().refused, 1u);
  EXPECT_EQ(d.counters().acked, 0u);
}

// A new path supersedes one that never went out (the transport was busy): the older one is not sent.
TEST(PathDelivery, ANewerPathSupersedesAnUnsentOne) {
  PathDelivery d;
  d.on_new();
  EXPECT_TRUE(d.waiting_to_go());
  d.on_new();
  EXPECT_TRUE(d.waiting_to_go());
  ASSERT_TRUE(d.due(0.0));
  d.on_sent(2, 0.0);
  EXPECT_FALSE(d.waiting_to_go());
  EXPECT_EQ(d.counters().unacknowledged, 1u);
}

}  // namespace
}  // namespace muitare::server
