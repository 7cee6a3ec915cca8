#include "shared/bus/mem/mem_bus.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace muitare::bus {
namespace {

can::Frame frame(uint32_t id, uint8_t len, bool fd = true, uint8_t fill = 0x55) {
  can::Frame f{};
  f.can_id = id | CAN_EFF_FLAG;
  f.len = len;
  f.flags = fd ? static_cast<uint8_t>(CANFD_FDF | CANFD_BRS) : 0;
  for (uint8_t i = 0; i < len; ++i) f.data[i] = fill;
  return f;
}

std::vector<uint32_t> drain_ids(MemPort& p, std::vector<TimeUs>* times = nullptr) {
  std::vector<uint32_t> ids;
  can::Frame f;
  TimeUs t;
  while (p.receive(f, &t) == can::ReceiveResult::kFrame) {
    ids.push_back(can::raw_id(f));
    if (times) times->push_back(t);
  }
  return ids;
}

TEST(MemBus, DeliversToEveryOtherPortWhenTransmissionCompletes) {
  MemBusConfig cfg;
  cfg.stuffing = StuffingModel::kWorstCase;
  MemBus bus(cfg);
  auto a = bus.attach();
  auto b = bus.attach();
  auto c = bus.attach();
  const can::Frame f = frame(0x1F334455, 64);
  const uint64_t d = bus.frame_duration_ns(f);
  EXPECT_EQ(d, 192600u);  // 57 nominal bits + 678 data bits, see frame_timing_test
  ASSERT_EQ(a->send(f, 0), can::SendResult::kSent);
  bus.advance_to(192);  // 192 us: the last bits are still on the wire
  EXPECT_TRUE(drain_ids(*b).empty());
  EXPECT_EQ(bus.next_event_us(), 193u);
  bus.advance_to(193);
  std::vector<TimeUs> times;
  EXPECT_EQ(drain_ids(*b, &times), std::vector<uint32_t>{0x1F334455});
  EXPECT_EQ(times, std::vector<TimeUs>{193});
  EXPECT_EQ(drain_ids(*c).size(), 1u);
  EXPECT_TRUE(drain_ids(*a).empty());  // no echo unless asked
  EXPECT_EQ(a->stats().tx_frames, 1u);
  EXPECT_EQ(a->stats().tx_payload_bytes, 64u);
  EXPECT_EQ(a->counters().tx_frames, 1u);
  EXPECT_EQ(b->counters().rx_frames, 1u);
}

TEST(MemBus, EchoesOwnFramesWhenAsked) {
  MemBus bus;
  PortOptions echo;
  echo.receive_own = true;
  auto a = bus.attach(echo);
  auto b = bus.attach();
  a->send(frame(1, 8), 0);
  b->send(frame(2, 8), 0);
  bus.advance_to(1000);
  EXPECT_EQ(drain_ids(*a), (std::vector<uint32_t>{1, 2}));
  EXPECT_EQ(drain_ids(*b), (std::vector<uint32_t>{1}));
}

TEST(MemBus, ArbitrationByIdentifierAmongWaitingFrames) {
  MemBus bus;
  auto a = bus.attach();
  auto b = bus.attach();
  auto c = bus.attach();
  auto rx = bus.attach();
  a->send(frame(0x300, 8), 0);
  b->send(frame(0x100, 8), 0);
  c->send(frame(0x200, 8), 0);
  bus.advance_to(10000);
  EXPECT_EQ(drain_ids(*rx), (std::vector<uint32_t>{0x100, 0x200, 0x300}));
  // Queueing delay: 0x300 waited for the other two frames.
  EXPECT_EQ(b->stats().queue_delay_max_ns, 0u);
  EXPECT_EQ(a->stats().queue_delay_max_ns,
            bus.frame_duration_ns(frame(0x100, 8)) + bus.frame_duration_ns(frame(0x200, 8)));
}

TEST(MemBus, AFrameOnTheWireIsNotPreempted) {
  MemBus bus;
  auto a = bus.attach();
  auto b = bus.attach();
  auto rx = bus.attach();
  a->send(frame(0x300, 64), 0);
  bus.advance_to(10);  // 0x300 started at 0
  b->send(frame(0x100, 8), 0);
  bus.advance_to(10000);
  EXPECT_EQ(drain_ids(*rx), (std::vector<uint32_t>{0x300, 0x100}));
  EXPECT_EQ(b->stats().queue_delay_max_ns, bus.frame_duration_ns(frame(0x300, 64)) - 10000);
}

TEST(MemBus, EachPortIsAFifo) {
  MemBus bus;
  auto a = bus.attach();
  auto rx = bus.attach();
  a->send(frame(0x300, 8), 0);
  a->send(frame(0x100, 8), 0);  // behind 0x300 in a's queue: cannot overtake it
  bus.advance_to(10000);
  EXPECT_EQ(drain_ids(*rx), (std::vector<uint32_t>{0x300, 0x100}));
}

TEST(MemBus, StandardBeatsExtendedWithTheSameBaseId) {
  MemBus bus;
  auto a = bus.attach();
  auto b = bus.attach();
  auto rx = bus.attach();
  can::Frame ext = frame(0x123u << 18, 8);  // base id 0x123, extension 0
  can::Frame std_frame = frame(0, 8);
  std_frame.can_id = 0x123;
  a->send(ext, 0);
  b->send(std_frame, 0);
  bus.advance_to(10000);
  can::Frame f;
  ASSERT_EQ(rx->receive(f, nullptr), can::ReceiveResult::kFrame);
  EXPECT_FALSE(can::is_extended(f));
}

TEST(MemBus, LoadOverWindowAndOverall) {
  MemBusConfig cfg;
  cfg.load_window_us = 10000;
  cfg.tx_queue_frames = 1000;
  MemBus bus(cfg);
  auto a = bus.attach();
  auto rx = bus.attach();
  const can::Frame f = frame(0x10, 64);
  const uint64_t d = bus.frame_duration_ns(f);
  // Keep the bus saturated for 20 ms: the window load is 100 %.
  const size_t n = static_cast<size_t>(20000000 / d) + 1;
  for (size_t i = 0; i < n; ++i) ASSERT_EQ(a->send(f, 0), can::SendResult::kSent);
  bus.advance_to(20000);
  EXPECT_NEAR(bus.load_percent_window(), 100.0, 0.01);
  EXPECT_NEAR(bus.load_percent_total(), 100.0, 0.01);
  // Then idle for 20 ms: the window empties, the overall figure halves.
  bus.advance_to(40000);
  EXPECT_NEAR(bus.load_percent_window(), 0.0, 0.01);
  EXPECT_NEAR(bus.load_percent_total(), 50.0, 1.0);
  EXPECT_EQ(bus.stats().frames, a->stats().tx_frames);
  EXPECT_EQ(a->stats().tx_payload_bytes, 64u * a->stats().tx_frames);
}

TEST(MemBus, ClassicBusRefusesFdAndUsesOneRate) {
  MemBusConfig cfg;
  cfg.fd_enabled = false;
  cfg.rates.nominal_bps = 500000;
  cfg.stuffing = StuffingModel::kWorstCase;
  MemBus bus(cfg);
  auto a = bus.attach();
  auto b = bus.attach();
  EXPECT_EQ(a->send(frame(1, 8, true), 0), can::SendResult::kError);
  EXPECT_EQ(a->counters().errors, 1u);
  ASSERT_EQ(a->send(frame(1, 8, false), 0), can::SendResult::kSent);
  bus.advance_to(319);
  EXPECT_TRUE(drain_ids(*b).empty());
  bus.advance_to(320);  // 160 bits at 500 kbit/s
  EXPECT_EQ(drain_ids(*b).size(), 1u);
}

TEST(MemBus, InvalidFramesAreRefused) {
  MemBus bus;
  auto a = bus.attach();
  can::Frame bad = frame(1, 9);  // 9 is no FD length
  EXPECT_EQ(a->send(bad, 0), can::SendResult::kError);
  can::Frame classic_long = frame(1, 12, false);
  EXPECT_EQ(a->send(classic_long, 0), can::SendResult::kError);
  can::Frame std_big{};
  std_big.can_id = 0x800;  // 11-bit frame with more than 11 bits of id
  EXPECT_EQ(a->send(std_big, 0), can::SendResult::kError);
  EXPECT_EQ(a->counters().errors, 3u);
}

TEST(MemBus, FullQueuesAreCountedNotBlocking) {
  MemBusConfig cfg;
  cfg.tx_queue_frames = 4;
  cfg.rx_queue_frames = 3;
  MemBus bus(cfg);
  auto a = bus.attach();
  auto b = bus.attach();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(a->send(frame(1, 8), 0), can::SendResult::kSent);
  EXPECT_EQ(a->send(frame(1, 8), 0), can::SendResult::kNoSpace);
  EXPECT_EQ(a->counters().tx_overflows, 1u);
  bus.advance_to(10000);
  EXPECT_EQ(b->rx_pending(), 3u);
  EXPECT_EQ(b->counters().rx_overflows, 1u);
}

TEST(MemBus, FiltersAsCanRaw) {
  MemBus bus;
  PortOptions only_0x10;
  only_0x10.add_filter(0x10 | CAN_EFF_FLAG, CAN_EFF_MASK | CAN_EFF_FLAG);
  auto a = bus.attach();
  auto b = bus.attach(only_0x10);
  a->send(frame(0x10, 8), 0);
  a->send(frame(0x11, 8), 0);
  bus.advance_to(10000);
  EXPECT_EQ(drain_ids(*b), std::vector<uint32_t>{0x10});
}

TEST(MemBus, PortsComeAndGo) {
  MemBus bus;
  auto a = bus.attach();
  auto b = bus.attach();
  a->send(frame(1, 64), 0);
  a->send(frame(1, 64), 0);
  bus.advance_to(0);  // the first frame is now on the wire, the second still queued
  a.reset();          // the sender leaves: the frame on the wire arrives, the queued one is gone
  bus.advance_to(10000);
  EXPECT_EQ(drain_ids(*b).size(), 1u);
  auto c = bus.attach();
  EXPECT_EQ(c->node(), 2u);
  c->send(frame(2, 8), 0);
  bus.advance_to(20000);
  EXPECT_EQ(drain_ids(*b), std::vector<uint32_t>{2});
}

TEST(MemBus, PortOutlivingTheBusFails) {
  std::unique_ptr<MemPort> p;
  {
    MemBus bus;
    p = bus.attach();
  }
  EXPECT_EQ(p->send(frame(1, 8), 0), can::SendResult::kError);
}

TEST(MemBus, ScheduledBusOffDropsQueuesAndRefusesSends) {
  MemBusConfig cfg;
  cfg.tx_queue_frames = 100;
  MemBus bus(cfg);
  auto a = bus.attach();
  auto b = bus.attach();
  bus.schedule_bus_off(1000, 2000);
  for (int i = 0; i < 50; ++i) a->send(frame(1, 64), 0);  // about 9.6 ms of traffic
  bus.advance_to(1500);
  EXPECT_TRUE(bus.bus_off_at(1500));
  EXPECT_EQ(a->send(frame(1, 8), 0), can::SendResult::kError);
  EXPECT_EQ(bus.faults().bus_off_refused, 1u);
  EXPECT_EQ(bus.faults().bus_off_periods, 1u);
  EXPECT_EQ(a->tx_pending(), 0u);
  const size_t before = drain_ids(*b).size();
  EXPECT_GE(before, 5u);  // about 1000 / 192.6 frames got through before the bus went off
  EXPECT_EQ(before + bus.faults().bus_off_dropped, 50u);  // the frame on the wire at 1000 us still completes
  bus.advance_to(2000);
  EXPECT_EQ(a->send(frame(2, 8), 0), can::SendResult::kSent);
  bus.advance_to(3000);
  EXPECT_EQ(drain_ids(*b).back(), 2u);
}

std::vector<uint32_t> run_faulty(uint64_t seed, FaultCounters* counters) {
  MemBusConfig cfg;
  cfg.tx_queue_frames = 2000;
  cfg.faults.seed = seed;
  cfg.faults.loss_probability = 0.1;
  cfg.faults.duplicate_probability = 0.1;
  cfg.faults.reorder_probability = 0.1;
  cfg.faults.reorder_window_us = 2000;
  MemBus bus(cfg);
  auto a = bus.attach();
  auto b = bus.attach();
  for (uint32_t i = 0; i < 1000; ++i) a->send(frame(i, 8), 0);
  bus.advance_to(1000000);
  *counters = bus.faults();
  return drain_ids(*b);
}

TEST(MemBus, SeededFaultsAreCountedAndReproducible) {
  FaultCounters c1, c2, c3;
  const auto r1 = run_faulty(7, &c1);
  const auto r2 = run_faulty(7, &c2);
  const auto r3 = run_faulty(8, &c3);
  EXPECT_EQ(r1, r2);
  EXPECT_NE(r1, r3);
  EXPECT_GT(c1.lost, 50u);
  EXPECT_LT(c1.lost, 150u);
  EXPECT_GT(c1.duplicated, 30u);
  EXPECT_GT(c1.reordered, 30u);
  EXPECT_EQ(r1.size(), 1000u - c1.lost + c1.duplicated);
  bool out_of_order = false;
  for (size_t i = 1; i < r1.size(); ++i) out_of_order = out_of_order || r1[i] < r1[i - 1];
  EXPECT_TRUE(out_of_order);
}

TEST(MemBus, CertainLossDeliversNothing) {
  MemBusConfig cfg;
  cfg.faults.loss_probability = 1.0;
  MemBus bus(cfg);
  auto a = bus.attach();
  auto b = bus.attach();
  for (int i = 0; i < 10; ++i) a->send(frame(1, 8), 0);
  bus.advance_to(100000);
  EXPECT_EQ(b->rx_pending(), 0u);
  EXPECT_EQ(bus.faults().lost, 10u);
  EXPECT_EQ(a->stats().tx_frames, 10u);  // the bus time was used all the same
}

TEST(MemBus, RandomBusOff) {
  MemBusConfig cfg;
  cfg.tx_queue_frames = 500;
  cfg.faults.bus_off_probability = 0.05;
  cfg.faults.bus_off_duration_us = 500;
  MemBus bus(cfg);
  auto a = bus.attach();
  auto b = bus.attach();
  uint64_t refused = 0;
  for (TimeUs t = 0; t < 200000; t += 200) {
    bus.advance_to(t);
    if (a->send(frame(1, 8), 0) == can::SendResult::kError) ++refused;
  }
  bus.advance_to(300000);
  EXPECT_GT(bus.faults().bus_off_periods, 10u);
  EXPECT_EQ(refused, bus.faults().bus_off_refused);
  EXPECT_GT(refused, 0u);
}

TEST(MemBus, TimeDoesNotGoBack) {
  MemBus bus;
  auto a = bus.attach();
  bus.advance_to(5000);
  bus.advance_to(100);
  EXPECT_EQ(bus.now_us(), 5000u);
  EXPECT_EQ(bus.next_event_us(), UINT64_MAX);
}

}  // namespace
}  // namespace muitare::bus
