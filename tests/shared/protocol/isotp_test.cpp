// ISO-TP conformance: the test plays the peer with hand-built frames and checks every frame our
// endpoint sends, including that nothing extra follows.
#include "shared/protocol/isotp.hpp"

#include <gtest/gtest.h>

#include <initializer_list>
#include <numeric>
#include <random>
#include <vector>

#include "fake_port.hpp"

namespace muitare::protocol::isotp {
namespace {

using test::FakePort;

constexpr NodeId kUs = 1;
constexpr NodeId kPeer = 0;
constexpr uint32_t kToPeer = isotp_id(kPeer, kUs);    // 0x18DA0001
constexpr uint32_t kFromPeer = isotp_id(kUs, kPeer);  // 0x18DA0100
constexpr TimeUs kMs = 1000;

Config classic() {
  Config c;
  c.tx_dl = 8;
  return c;
}

can::Frame peer_frame(std::initializer_list<uint8_t> bytes, bool fd = false) {
  std::vector<uint8_t> v(bytes);
  return can::make_frame(kFromPeer, v.data(), static_cast<uint8_t>(v.size()), fd);
}
can::Frame peer_frame(const std::vector<uint8_t>& v, bool fd) {
  return can::make_frame(kFromPeer, v.data(), static_cast<uint8_t>(v.size()), fd);
}

std::vector<uint8_t> bytes_of(const can::Frame& f) { return std::vector<uint8_t>(f.data, f.data + f.len); }

std::vector<uint8_t> pattern(size_t n) {
  std::vector<uint8_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<uint8_t>(i * 7 + 1);
  return v;
}

template <typename E>
std::vector<Event> events(E& ep) {
  std::vector<Event> out;
  Event e;
  while (ep.poll_event(e)) out.push_back(e);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Sender

TEST(IsoTpSender, ClassicSingleFrameIsPadded) {
  Endpoint<1, 256> ep(kUs, classic());
  FakePort port;
  const auto msg = pattern(5);
  ASSERT_EQ(ep.send(kPeer, msg.data(), msg.size(), 0), Status::kOk);
  EXPECT_EQ(ep.send(kPeer, msg.data(), msg.size(), 0), Status::kBusy);
  ep.step(0, port);
  auto sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(sent[0].can_id, kToPeer | CAN_EFF_FLAG);
  EXPECT_FALSE(can::is_fd(sent[0]));
  EXPECT_EQ(bytes_of(sent[0]), (std::vector<uint8_t>{0x05, 1, 8, 15, 22, 29, 0xCC, 0xCC}));
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].direction, Direction::kTx);
  EXPECT_EQ(ev[0].result, NResult::kOk);
  EXPECT_EQ(ev[0].size, 5u);
  ep.step(10 * kMs, port);
  EXPECT_TRUE(port.take().empty());
  EXPECT_FALSE(ep.tx_busy(kPeer));
}

TEST(IsoTpSender, UnpaddedClassicAndFdSingleFrames) {
  Config c = classic();
  c.pad = false;
  Endpoint<1, 256> ep(kUs, c);
  FakePort port;
  const auto msg = pattern(3);
  ASSERT_EQ(ep.send(kPeer, msg.data(), msg.size(), 0), Status::kOk);
  ep.step(0, port);
  auto sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(bytes_of(sent[0]), (std::vector<uint8_t>{0x03, 1, 8, 15}));

  Endpoint<1, 256> fd(kUs, Config{});  // TX_DL 64
  const auto big = pattern(20);
  ASSERT_EQ(fd.send(kPeer, big.data(), big.size(), 0), Status::kOk);
  fd.step(0, port);
  sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_TRUE(can::is_fd(sent[0]));
  EXPECT_EQ(sent[0].flags, CANFD_FDF | CANFD_BRS);
  ASSERT_EQ(sent[0].len, 24);  // 2 + 20 rounded up to a DLC
  EXPECT_EQ(sent[0].data[0], 0x00);
  EXPECT_EQ(sent[0].data[1], 20);
  EXPECT_EQ(sent[0].data[2], 1);
  EXPECT_EQ(sent[0].data[22], 0xCC);
  EXPECT_EQ(sent[0].data[23], 0xCC);
  // 62 bytes is the largest FD single frame; 63 needs a first frame.
  const auto sf_max = pattern(62);
  ASSERT_EQ(fd.send(kPeer, sf_max.data(), sf_max.size(), 0), Status::kOk);
  fd.step(0, port);
  sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(sent[0].len, 64);
  EXPECT_EQ(sent[0].data[1], 62);
}

TEST(IsoTpSender, ClassicMultiFrameWaitsForFlowControl) {
  Endpoint<1, 256> ep(kUs, classic());
  FakePort port;
  const auto msg = pattern(19);
  ASSERT_EQ(ep.send(kPeer, msg.data(), msg.size(), 0), Status::kOk);
  ep.step(0, port);
  auto sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(bytes_of(sent[0]), (std::vector<uint8_t>{0x10, 19, 1, 8, 15, 22, 29, 36}));
  ep.step(5 * kMs, port);
  EXPECT_TRUE(port.take().empty()) << "no CF before the flow control";
  EXPECT_TRUE(ep.on_frame(peer_frame({0x30, 0x00, 0x00}), 6 * kMs));
  ep.step(6 * kMs, port);
  sent = port.take();
  ASSERT_EQ(sent.size(), 2u);
  EXPECT_EQ(bytes_of(sent[0]), (std::vector<uint8_t>{0x21, 43, 50, 57, 64, 71, 78, 85}));
  EXPECT_EQ(bytes_of(sent[1]), (std::vector<uint8_t>{0x22, 92, 99, 106, 113, 120, 127, 0xCC}));  // padded
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].result, NResult::kOk);
  ep.step(7 * kMs, port);
  EXPECT_TRUE(port.take().empty());
  EXPECT_EQ(ep.counters().messages_sent, 1u);
  EXPECT_EQ(ep.counters().frames_out, 3u);
}

TEST(IsoTpSender, BlockSizeAndSequenceNumberWrap) {
  Endpoint<1, 512> ep(kUs, classic());
  FakePort port;
  const auto msg = pattern(6 + 7 * 20);  // FF + 20 CFs: SN runs 1..15, 0..4
  ASSERT_EQ(ep.send(kPeer, msg.data(), msg.size(), 0), Status::kOk);
  ep.step(0, port);
  ASSERT_EQ(port.take().size(), 1u);
  std::vector<uint8_t> sns;
  TimeUs t = 1;
  while (sns.size() < 20) {
    ASSERT_TRUE(ep.on_frame(peer_frame({0x30, 0x03, 0x00}), t));  // BS = 3
    ep.step(t, port);
    auto sent = port.take();
    ASSERT_EQ(sent.size(), std::min<size_t>(3, 20 - sns.size()));
    for (auto& f : sent) sns.push_back(f.data[0]);
    ep.step(t + 1, port);
    EXPECT_TRUE(port.take().empty()) << "must wait for the next FC after a block";
    t += 10;
  }
  for (size_t i = 0; i < sns.size(); ++i) EXPECT_EQ(sns[i], 0x20 | ((i + 1) & 0xF)) << i;
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].result, NResult::kOk);
}

TEST(IsoTpSender, StMinSpacesConsecutiveFrames) {
  Endpoint<1, 256> ep(kUs, classic());
  FakePort port;
  const auto msg = pattern(6 + 7 * 3);
  ASSERT_EQ(ep.send(kPeer, msg.data(), msg.size(), 0), Status::kOk);
  ep.step(0, port);
  port.take();
  ep.on_frame(peer_frame({0x30, 0x00, 0x0A}), 100);  // STmin 10 ms
  ep.step(100, port);
  EXPECT_EQ(port.take().size(), 1u);
  ep.step(100 + 9 * kMs, port);
  EXPECT_TRUE(port.take().empty());
  EXPECT_EQ(ep.next_wakeup(), 100 + 10 * kMs);
  ep.step(100 + 10 * kMs, port);
  EXPECT_EQ(port.take().size(), 1u);
  ep.step(100 + 20 * kMs, port);
  EXPECT_EQ(port.take().size(), 1u);
  EXPECT_EQ(events(ep).size(), 1u);

  // 0xF3 = 300 us.
  ASSERT_EQ(ep.send(kPeer, msg.data(), msg.size(), 0), Status::kOk);
  ep.step(0, port);
  port.take();
  ep.on_frame(peer_frame({0x30, 0x00, 0xF3}), 1000);
  ep.step(1000, port);
  EXPECT_EQ(port.take().size(), 1u);
  ep.step(1299, port);
  EXPECT_TRUE(port.take().empty());
  ep.step(1300, port);
  EXPECT_EQ(port.take().size(), 1u);
  EXPECT_EQ(st_min_us(0x80), 127000u);  // reserved code: longest STmin
  EXPECT_EQ(st_min_us(0xFA), 127000u);
  EXPECT_EQ(st_min_us(0xF9), 900u);
}

TEST(IsoTpSender, WaitFramesRestartNbsUntilTheLimit) {
  Config c = classic();
  c.max_wait_frames = 2;
  c.n_bs_us = 100 * kMs;
  Endpoint<1, 256> ep(kUs, c);
  FakePort port;
  const auto msg = pattern(30);
  ASSERT_EQ(ep.send(kPeer, msg.data(), msg.size(), 0), Status::kOk);
  ep.step(0, port);
  port.take();
  ep.on_frame(peer_frame({0x31, 0, 0}), 90 * kMs);  // WAIT
  ep.step(90 * kMs, port);
  ep.step(150 * kMs, port);  // past the first N_Bs: the WAIT restarted it
  EXPECT_TRUE(port.take().empty());
  EXPECT_TRUE(events(ep).empty());
  ep.on_frame(peer_frame({0x31, 0, 0}), 160 * kMs);
  ep.step(160 * kMs, port);
  ep.on_frame(peer_frame({0x31, 0, 0}), 170 * kMs);  // third WAIT > N_WFTmax = 2
  ep.step(170 * kMs, port);
  EXPECT_TRUE(port.take().empty());
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].result, NResult::kWftOvrn);
  EXPECT_FALSE(ep.tx_busy(kPeer));
}

TEST(IsoTpSender, WaitThenContinue) {
  Endpoint<1, 256> ep(kUs, classic());
  FakePort port;
  const auto msg = pattern(13);
  ep.send(kPeer, msg.data(), msg.size(), 0);
  ep.step(0, port);
  port.take();
  ep.on_frame(peer_frame({0x31, 0, 0}), 10);
  ep.step(10, port);
  EXPECT_TRUE(port.take().empty());
  ep.on_frame(peer_frame({0x30, 0, 0}), 20);
  ep.step(20, port);
  EXPECT_EQ(port.take().size(), 1u);
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].result, NResult::kOk);
}

TEST(IsoTpSender, OverflowInvalidFsAndNbsTimeout) {
  struct Case {
    std::vector<uint8_t> fc;
    NResult expect;
  };
  for (const Case& k : {Case{{0x32, 0, 0}, NResult::kBufferOvflw}, Case{{0x33, 0, 0}, NResult::kInvalidFs},
                        Case{{0x3F, 0, 0}, NResult::kInvalidFs}}) {
    Endpoint<1, 256> ep(kUs, classic());
    FakePort port;
    const auto msg = pattern(30);
    ep.send(kPeer, msg.data(), msg.size(), 0);
    ep.step(0, port);
    port.take();
    ep.on_frame(peer_frame(k.fc, false), 10);
    ep.step(10, port);
    EXPECT_TRUE(port.take().empty());
    auto ev = events(ep);
    ASSERT_EQ(ev.size(), 1u);
    EXPECT_EQ(ev[0].result, k.expect);
  }
  Config c = classic();
  c.n_bs_us = 50 * kMs;
  Endpoint<1, 256> ep(kUs, c);
  FakePort port;
  const auto msg = pattern(30);
  ep.send(kPeer, msg.data(), msg.size(), 0);
  ep.step(0, port);
  port.take();
  ep.step(50 * kMs, port);
  EXPECT_TRUE(events(ep).empty());
  ep.step(50 * kMs + 1, port);
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].result, NResult::kTimeoutBs);
  // A late flow control is ignored and sends nothing.
  ep.on_frame(peer_frame({0x30, 0, 0}), 60 * kMs);
  ep.step(60 * kMs, port);
  EXPECT_TRUE(port.take().empty());
  EXPECT_EQ(ep.counters().results[static_cast<size_t>(NResult::kTimeoutBs)], 1u);
}

TEST(IsoTpSender, ShortFlowControlIsIgnored) {
  Endpoint<1, 256> ep(kUs, classic());
  FakePort port;
  const auto msg = pattern(30);
  ep.send(kPeer, msg.data(), msg.size(), 0);
  ep.step(0, port);
  port.take();
  const auto ignored = ep.counters().frames_ignored;
  ep.on_frame(peer_frame({0x30, 0x00}), 5);  // 2 bytes: not a flow control
  ep.step(5, port);
  EXPECT_TRUE(port.take().empty());
  EXPECT_EQ(ep.counters().frames_ignored, ignored + 1);
}

TEST(IsoTpSender, NasTimeoutWhenThePortStaysFull) {
  Config c = classic();
  c.n_as_us = 20 * kMs;
  Endpoint<1, 256> ep(kUs, c);
  FakePort port;
  port.refuse = true;
  const auto msg = pattern(4);
  ep.send(kPeer, msg.data(), msg.size(), 0);
  ep.step(10 * kMs, port);
  ep.step(20 * kMs, port);
  EXPECT_TRUE(events(ep).empty());
  ep.step(20 * kMs + 1, port);
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].result, NResult::kTimeoutA);
  // A port that refuses for a while, then accepts: the transfer resumes.
  port.refuse = true;
  const auto long_msg = pattern(20);
  ep.send(kPeer, long_msg.data(), long_msg.size(), 100 * kMs);
  ep.step(100 * kMs, port);
  port.refuse = false;
  ep.step(101 * kMs, port);
  EXPECT_EQ(port.take().size(), 1u);
  ep.on_frame(peer_frame({0x30, 0, 0}), 102 * kMs);
  port.capacity = 1;  // room for one CF only
  ep.step(102 * kMs, port);
  EXPECT_EQ(port.take().size(), 1u);
  port.capacity = -1;
  ep.step(103 * kMs, port);
  EXPECT_EQ(port.take().size(), 1u);
  ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].result, NResult::kOk);
}

TEST(IsoTpSender, PortErrorEndsTheTransfer) {
  Endpoint<1, 256> ep(kUs, classic());
  FakePort port;
  port.fail = true;
  const auto msg = pattern(4);
  ep.send(kPeer, msg.data(), msg.size(), 0);
  ep.step(0, port);
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].result, NResult::kError);
}

TEST(IsoTpSender, EscapedFirstFrameForLongMessages) {
  Endpoint<1, 8192> ep(kUs, Config{});
  FakePort port;
  const auto msg = pattern(5000);
  ASSERT_EQ(ep.send(kPeer, msg.data(), msg.size(), 0), Status::kOk);
  ep.step(0, port);
  auto sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  ASSERT_EQ(sent[0].len, 64);
  EXPECT_EQ(std::vector<uint8_t>(sent[0].data, sent[0].data + 7),
            (std::vector<uint8_t>{0x10, 0x00, 0x00, 0x00, 0x13, 0x88, 1}));
  ep.on_frame(peer_frame({0x30, 0, 0}, true), 1);
  ep.step(1, port);
  sent = port.take();
  // 5000 - 58 = 4942 bytes in CFs of 63 bytes: 79 CFs, the last with 28 bytes (frame of 32).
  ASSERT_EQ(sent.size(), 79u);
  EXPECT_EQ(frames_for(5000, 64), 80u);
  EXPECT_EQ(sent.back().len, 32);
  EXPECT_EQ(sent.back().data[29], 0xCC);
  // A 4095-byte message still uses the 12-bit length.
  const auto m4095 = pattern(4095);
  ep.send(kPeer, m4095.data(), m4095.size(), 2);
  ep.step(2, port);
  sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(sent[0].data[0], 0x1F);
  EXPECT_EQ(sent[0].data[1], 0xFF);
}

TEST(IsoTpSender, RefusesWhatDoesNotFit) {
  Endpoint<1, 100> ep(kUs, classic());
  const auto msg = pattern(101);
  EXPECT_EQ(ep.send(kPeer, msg.data(), msg.size(), 0), Status::kNoSpace);
  EXPECT_EQ(ep.send(kPeer, msg.data(), 0, 0), Status::kInvalidArgument);
  EXPECT_EQ(ep.send(kUs, msg.data(), 10, 0), Status::kInvalidArgument);
  EXPECT_EQ(ep.send(2, msg.data(), 10, 0), Status::kNoSpace) << "the one peer slot is bound to kPeer";
  EXPECT_EQ(ep.counters().no_peer_slot, 1u);
  EXPECT_EQ(ep.send(kPeer, msg.data(), 10, 0), Status::kOk);
  Config bad;
  bad.tx_dl = 10;
  Endpoint<1, 100> invalid(kUs, bad);
  EXPECT_EQ(invalid.send(kPeer, msg.data(), 10, 0), Status::kInvalidArgument);
}

// ---------------------------------------------------------------------------------------------
// Receiver

TEST(IsoTpReceiver, ClassicMultiFrameWithFlowControl) {
  Config c = classic();
  c.st_min = 0x05;
  Endpoint<1, 256> ep(kUs, c);
  FakePort port;
  EXPECT_TRUE(ep.on_frame(peer_frame({0x10, 0x14, 1, 2, 3, 4, 5, 6}), 0));
  ep.step(0, port);
  auto sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(sent[0].can_id, kToPeer | CAN_EFF_FLAG);
  EXPECT_EQ(bytes_of(sent[0]), (std::vector<uint8_t>{0x30, 0x00, 0x05, 0xCC, 0xCC, 0xCC, 0xCC, 0xCC}));
  ep.on_frame(peer_frame({0x21, 7, 8, 9, 10, 11, 12, 13}), 1);
  ep.step(1, port);
  RxMessage m;
  EXPECT_FALSE(ep.next_message(m));
  ep.on_frame(peer_frame({0x22, 14, 15, 16, 17, 18, 19, 20, 0xCC}), 2);  // 9 bytes: not classic
  ep.on_frame(peer_frame({0x22, 14, 15, 16, 17, 18, 19, 20}), 2);
  ep.step(2, port);
  EXPECT_TRUE(port.take().empty()) << "BS 0: one FC per message";
  ASSERT_TRUE(ep.next_message(m));
  EXPECT_EQ(m.peer, kPeer);
  ASSERT_EQ(m.size, 20u);
  std::vector<uint8_t> want(20);
  std::iota(want.begin(), want.end(), uint8_t{1});
  EXPECT_EQ(std::vector<uint8_t>(m.data, m.data + m.size), want);
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].direction, Direction::kRx);
  EXPECT_EQ(ev[0].result, NResult::kOk);
  ep.release(kPeer);
  EXPECT_FALSE(ep.next_message(m));
  EXPECT_EQ(ep.counters().messages_received, 1u);
}

TEST(IsoTpReceiver, BlockSizeAsksForMore) {
  Config c = classic();
  c.block_size = 2;
  Endpoint<1, 256> ep(kUs, c);
  FakePort port;
  ep.on_frame(peer_frame({0x10, 34, 0, 0, 0, 0, 0, 0}), 0);  // 6 + 4 CFs of 7
  ep.step(0, port);
  auto sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(sent[0].data[1], 2);
  ep.on_frame(peer_frame({0x21, 0, 0, 0, 0, 0, 0, 0}), 1);
  ep.step(1, port);
  EXPECT_TRUE(port.take().empty());
  ep.on_frame(peer_frame({0x22, 0, 0, 0, 0, 0, 0, 0}), 2);
  ep.step(2, port);
  sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(sent[0].data[0], 0x30);
  ep.on_frame(peer_frame({0x23, 0, 0, 0, 0, 0, 0, 0}), 3);
  ep.on_frame(peer_frame({0x24, 0, 0, 0, 0, 0, 0, 0}), 3);
  ep.step(3, port);
  EXPECT_TRUE(port.take().empty()) << "the last block ends the message, no FC";
  RxMessage m;
  EXPECT_TRUE(ep.next_message(m));
}

TEST(IsoTpReceiver, WrongSequenceNumberAborts) {
  Endpoint<1, 256> ep(kUs, classic());
  FakePort port;
  ep.on_frame(peer_frame({0x10, 20, 0, 0, 0, 0, 0, 0}), 0);
  ep.step(0, port);
  port.take();
  ep.on_frame(peer_frame({0x23, 0, 0, 0, 0, 0, 0, 0}), 1);  // expected SN 1 (SN 2 would be held: below)
  ep.step(1, port);
  EXPECT_TRUE(port.take().empty());
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].result, NResult::kWrongSn);
  const auto ignored = ep.counters().frames_ignored;
  ep.on_frame(peer_frame({0x21, 0, 0, 0, 0, 0, 0, 0}), 2);  // the transfer is gone
  EXPECT_EQ(ep.counters().frames_ignored, ignored + 1);
  RxMessage m;
  EXPECT_FALSE(ep.next_message(m));
}

// The bus delivers a consecutive frame twice (CAN's double reception): the repeat is dropped and
// counted, the message completes. A repeated SN with other bytes is still a wrong SN.
TEST(IsoTpReceiver, AnExactRepeatOfTheLastConsecutiveFrameIsDropped) {
  Endpoint<1, 256> ep(kUs, classic());
  FakePort port;
  ep.on_frame(peer_frame({0x10, 20, 1, 2, 3, 4, 5, 6}), 0);
  ep.step(0, port);
  port.take();
  ep.on_frame(peer_frame({0x21, 7, 8, 9, 10, 11, 12, 13}), 1);
  ep.on_frame(peer_frame({0x21, 7, 8, 9, 10, 11, 12, 13}), 1);  // the duplicate
  ep.on_frame(peer_frame({0x22, 14, 15, 16, 17, 18, 19, 20}), 2);
  ep.step(2, port);
  EXPECT_EQ(ep.counters().duplicate_frames, 1u);
  RxMessage m;
  ASSERT_TRUE(ep.next_message(m));
  ASSERT_EQ(m.size, 20u);
  for (size_t i = 0; i < 20; ++i) EXPECT_EQ(m.data[i], i + 1);
  ep.release(m.peer);

  ep.on_frame(peer_frame({0x10, 20, 1, 2, 3, 4, 5, 6}), 10);
  ep.step(10, port);
  port.take();
  ep.on_frame(peer_frame({0x21, 7, 8, 9, 10, 11, 12, 13}), 11);
  ep.on_frame(peer_frame({0x21, 7, 8, 9, 10, 11, 12, 99}), 11);  // same SN, other data: not a repeat
  ep.step(11, port);
  auto ev = events(ep);
  ASSERT_FALSE(ev.empty());
  EXPECT_EQ(ev.back().result, NResult::kWrongSn);
  EXPECT_EQ(ep.counters().duplicate_frames, 1u);
  EXPECT_FALSE(ep.next_message(m));
}

// Session 5: the bus swaps two consecutive frames (reordering within its window): the early one is
// held for the one it overtook and the message completes. Two frames early, or a second early frame
// while one is held, still abort with N_WRONG_SN; a frame lost (not reordered) still ends the transfer
// at the next one; nothing is sent that would not be sent otherwise.
TEST(IsoTpReceiver, AConsecutiveFrameOvertakenByTheNextIsHeldAndTakenInOrder) {
  Endpoint<1, 256> ep(kUs, classic());
  FakePort port;
  ep.on_frame(peer_frame({0x10, 27, 1, 2, 3, 4, 5, 6}), 0);
  ep.step(0, port);
  port.take();
  ep.on_frame(peer_frame({0x22, 14, 15, 16, 17, 18, 19, 20}), 1);  // SN 2 before SN 1
  ep.on_frame(peer_frame({0x22, 14, 15, 16, 17, 18, 19, 20}), 1);  // and its bus duplicate
  ep.on_frame(peer_frame({0x21, 7, 8, 9, 10, 11, 12, 13}), 2);
  ep.on_frame(peer_frame({0x23, 21, 22, 23, 24, 25, 26, 27}), 3);
  ep.step(3, port);
  EXPECT_TRUE(port.take().empty());
  EXPECT_EQ(ep.counters().reordered_frames, 1u);
  EXPECT_EQ(ep.counters().duplicate_frames, 1u);
  RxMessage m;
  ASSERT_TRUE(ep.next_message(m));
  ASSERT_EQ(m.size, 27u);
  for (size_t i = 0; i < 27; ++i) EXPECT_EQ(m.data[i], i + 1);
  ep.release(m.peer);
  EXPECT_EQ(events(ep).size(), 1u);  // the one kOk

  // The last CF overtaking the one before it: held, and the message completes with both.
  ep.on_frame(peer_frame({0x10, 20, 1, 2, 3, 4, 5, 6}), 10);
  ep.step(10, port);
  port.take();
  ep.on_frame(peer_frame({0x22, 14, 15, 16, 17, 18, 19, 20}), 11);
  ep.on_frame(peer_frame({0x21, 7, 8, 9, 10, 11, 12, 13}), 11);
  ep.step(11, port);
  ASSERT_TRUE(ep.next_message(m));
  EXPECT_EQ(m.size, 20u);
  EXPECT_EQ(m.data[19], 20);
  ep.release(m.peer);
  events(ep);

  // A lost CF (SN 1 never comes): the held SN 2 and then SN 3 end it with N_WRONG_SN.
  ep.on_frame(peer_frame({0x10, 27, 1, 2, 3, 4, 5, 6}), 20);
  ep.step(20, port);
  port.take();
  ep.on_frame(peer_frame({0x22, 14, 15, 16, 17, 18, 19, 20}), 21);
  ep.on_frame(peer_frame({0x23, 21, 22, 23, 24, 25, 26, 27}), 22);
  ep.step(22, port);
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].result, NResult::kWrongSn);
  EXPECT_FALSE(ep.next_message(m));
  EXPECT_EQ(ep.counters().reordered_frames, 2u);
}

// With a block size the receiver never holds a frame beyond the block (the sender waits for flow
// control there: such a frame cannot be ours).
TEST(IsoTpReceiver, AnEarlyFrameBeyondTheBlockAborts) {
  Config c = classic();
  c.block_size = 2;
  Endpoint<1, 256> ep(kUs, c);
  FakePort port;
  ep.on_frame(peer_frame({0x10, 40, 1, 2, 3, 4, 5, 6}), 0);
  ep.step(0, port);
  port.take();
  ep.on_frame(peer_frame({0x21, 7, 8, 9, 10, 11, 12, 13}), 1);
  ep.on_frame(peer_frame({0x23, 0, 0, 0, 0, 0, 0, 0}), 2);  // SN 3: beyond the block of 2
  ep.step(2, port);
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].result, NResult::kWrongSn);
}

TEST(IsoTpReceiver, NcrTimeout) {
  Config c = classic();
  c.n_cr_us = 30 * kMs;
  Endpoint<1, 256> ep(kUs, c);
  FakePort port;
  ep.on_frame(peer_frame({0x10, 20, 0, 0, 0, 0, 0, 0}), 0);
  ep.step(0, port);
  port.take();
  ep.on_frame(peer_frame({0x21, 0, 0, 0, 0, 0, 0, 0}), 10 * kMs);
  ep.step(40 * kMs, port);  // N_Cr restarts at every CF
  EXPECT_TRUE(events(ep).empty());
  ep.step(40 * kMs + 1, port);
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].result, NResult::kTimeoutCr);
  EXPECT_TRUE(port.take().empty());
}

TEST(IsoTpReceiver, OverflowIsAnsweredAtTheFirstFrame) {
  Endpoint<1, 64> ep(kUs, classic());
  FakePort port;
  ep.on_frame(peer_frame({0x10, 65, 0, 0, 0, 0, 0, 0}), 0);
  ep.step(0, port);
  auto sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(bytes_of(sent[0]), (std::vector<uint8_t>{0x32, 0, 0, 0xCC, 0xCC, 0xCC, 0xCC, 0xCC}));
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].result, NResult::kBufferOvflw);
  EXPECT_EQ(ev[0].size, 65u);
  ep.on_frame(peer_frame({0x21, 0, 0, 0, 0, 0, 0, 0}), 1);
  ep.step(1, port);
  EXPECT_TRUE(port.take().empty());
  // Exactly the buffer size fits.
  ep.on_frame(peer_frame({0x10, 64, 0, 0, 0, 0, 0, 0}), 2);
  ep.step(2, port);
  sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(sent[0].data[0], 0x30);
}

TEST(IsoTpReceiver, HeldMessageAnswersTheNextFirstFrameWithWait) {
  Config c = classic();
  c.wait_interval_us = 50 * kMs;
  Endpoint<1, 256> ep(kUs, c);
  FakePort port;
  ep.on_frame(peer_frame({0x03, 9, 9, 9}), 0);
  ep.step(0, port);
  EXPECT_TRUE(port.take().empty());
  ep.on_frame(peer_frame({0x10, 20, 1, 2, 3, 4, 5, 6}), 1);  // the SF above is still held
  ep.step(1, port);
  auto sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(bytes_of(sent[0]), (std::vector<uint8_t>{0x31, 0, 0, 0xCC, 0xCC, 0xCC, 0xCC, 0xCC}));
  ep.step(50 * kMs, port);
  EXPECT_TRUE(port.take().empty()) << "the next WAIT only after wait_interval";
  ep.step(50 * kMs + 1, port);
  sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(sent[0].data[0], 0x31);
  RxMessage m;
  ASSERT_TRUE(ep.next_message(m));
  EXPECT_EQ(m.size, 3u);
  EXPECT_EQ(m.data[0], 9);
  ep.release(kPeer);
  EXPECT_EQ(ep.next_wakeup(), 0u);
  ep.step(60 * kMs, port);
  sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(sent[0].data[0], 0x30) << "CTS once the buffer is free";
  ep.on_frame(peer_frame({0x21, 7, 8, 9, 10, 11, 12, 13}), 61 * kMs);
  ep.on_frame(peer_frame({0x22, 14, 15, 16, 17, 18, 19, 20}), 61 * kMs);
  ep.step(61 * kMs, port);
  ASSERT_TRUE(ep.next_message(m));
  ASSERT_EQ(m.size, 20u);
  EXPECT_EQ(m.data[0], 1);
  EXPECT_EQ(m.data[19], 20);
  EXPECT_TRUE(port.take().empty());
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].result, NResult::kOk);
  EXPECT_EQ(ev[1].result, NResult::kOk);
}

TEST(IsoTpReceiver, TooManyWaitsEndInOverflow) {
  Config c = classic();
  c.max_wait_frames = 2;
  c.wait_interval_us = 10 * kMs;
  Endpoint<1, 256> ep(kUs, c);
  FakePort port;
  ep.on_frame(peer_frame({0x03, 9, 9, 9}), 0);
  ep.on_frame(peer_frame({0x10, 20, 1, 2, 3, 4, 5, 6}), 0);
  std::vector<uint8_t> fcs;
  for (TimeUs t = 0; t <= 100 * kMs; t += kMs) {
    ep.step(t, port);
    for (auto& f : port.take()) fcs.push_back(f.data[0]);
  }
  EXPECT_EQ(fcs, (std::vector<uint8_t>{0x31, 0x31, 0x32}));
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[1].result, NResult::kWftOvrn);
  RxMessage m;
  ASSERT_TRUE(ep.next_message(m));
  EXPECT_EQ(m.size, 3u);
}

TEST(IsoTpReceiver, SingleFrameWaitsForTheHeldMessage) {
  Endpoint<1, 256> ep(kUs, classic());
  FakePort port;
  ep.on_frame(peer_frame({0x02, 1, 1}), 0);
  ep.on_frame(peer_frame({0x02, 2, 2}), 0);
  ep.step(0, port);
  RxMessage m;
  ASSERT_TRUE(ep.next_message(m));
  EXPECT_EQ(m.data[0], 1);
  ep.release(kPeer);
  ep.step(1, port);
  ASSERT_TRUE(ep.next_message(m));
  EXPECT_EQ(m.data[0], 2);
  EXPECT_TRUE(port.take().empty());
}

TEST(IsoTpReceiver, OversizedFirstFrameOverflowsEvenWhileHeld) {
  Endpoint<1, 64> ep(kUs, classic());
  FakePort port;
  ep.on_frame(peer_frame({0x03, 9, 9, 9}), 0);
  ep.on_frame(peer_frame({0x10, 65, 0, 0, 0, 0, 0, 0}), 1);
  ep.step(1, port);
  auto sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_EQ(sent[0].data[0], 0x32);
}

TEST(IsoTpReceiver, NewFirstOrSingleFrameInterruptsAReception) {
  Endpoint<1, 256> ep(kUs, classic());
  FakePort port;
  ep.on_frame(peer_frame({0x10, 20, 0, 0, 0, 0, 0, 0}), 0);
  ep.step(0, port);
  port.take();
  ep.on_frame(peer_frame({0x10, 10, 1, 2, 3, 4, 5, 6}), 1);
  ep.step(1, port);
  auto sent = port.take();
  ASSERT_EQ(sent.size(), 1u);  // a CTS for the new transfer
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].result, NResult::kUnexpPdu);
  EXPECT_EQ(ev[0].size, 20u);
  ep.on_frame(peer_frame({0x21, 7, 8, 9, 10, 0xCC, 0xCC, 0xCC}), 2);
  ep.step(2, port);
  RxMessage m;
  ASSERT_TRUE(ep.next_message(m));
  EXPECT_EQ(m.size, 10u);
  EXPECT_EQ(m.data[9], 10);
  ep.release(kPeer);
  ep.on_frame(peer_frame({0x10, 20, 0, 0, 0, 0, 0, 0}), 3);
  ep.step(3, port);
  port.take();
  ep.on_frame(peer_frame({0x02, 0xAB, 0xCD}), 4);
  ep.step(4, port);
  ev = events(ep);
  ASSERT_EQ(ev.size(), 3u);
  EXPECT_EQ(ev[1].result, NResult::kUnexpPdu);
  EXPECT_EQ(ev[2].result, NResult::kOk);
  ASSERT_TRUE(ep.next_message(m));
  EXPECT_EQ(m.size, 2u);
  EXPECT_TRUE(port.take().empty());
}

TEST(IsoTpReceiver, FdEscapesAndLengthRules) {
  Endpoint<1, 8192> ep(kUs, Config{});
  FakePort port;
  // SF with the escape in a 24-byte frame.
  std::vector<uint8_t> sf(24, 0xCC);
  sf[0] = 0x00;
  sf[1] = 20;
  ep.on_frame(peer_frame(sf, true), 0);
  ep.step(0, port);
  RxMessage m;
  ASSERT_TRUE(ep.next_message(m));
  EXPECT_EQ(m.size, 20u);
  ep.release(kPeer);
  // Escape SF_DL that a classic SF could carry is not allowed; SF_DL beyond the frame is malformed.
  sf[1] = 5;
  EXPECT_TRUE(ep.on_frame(peer_frame(sf, true), 1));
  sf[1] = 23;
  ep.on_frame(peer_frame(sf, true), 1);
  ep.step(1, port);
  EXPECT_FALSE(ep.next_message(m));
  EXPECT_TRUE(events(ep).size() == 1);  // only the first SF

  // FF with the 32-bit escape: 5000 bytes in a 64-byte FF.
  std::vector<uint8_t> ff(64, 0);
  ff[0] = 0x10;
  ff[4] = 0x13;
  ff[5] = 0x88;
  ep.on_frame(peer_frame(ff, true), 2);
  ep.step(2, port);
  auto sent = port.take();
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_TRUE(can::is_fd(sent[0]));
  EXPECT_EQ(sent[0].len, 8);  // FC of 3 bytes, padded to 8
  EXPECT_EQ(sent[0].data[0], 0x30);
  size_t left = 5000 - 58;
  uint8_t sn = 1;
  while (left > 63) {
    std::vector<uint8_t> cf(64, 0x55);
    cf[0] = static_cast<uint8_t>(0x20 | sn);
    ep.on_frame(peer_frame(cf, true), 3);
    sn = (sn + 1) & 0xF;
    left -= 63;
  }
  std::vector<uint8_t> last(can::fd_round_up(left + 1), 0xCC);
  last[0] = static_cast<uint8_t>(0x20 | sn);
  ep.on_frame(peer_frame(last, true), 4);
  ep.step(4, port);
  ASSERT_TRUE(ep.next_message(m));
  EXPECT_EQ(m.size, 5000u);
  EXPECT_TRUE(port.take().empty());
  ep.release(kPeer);
  ASSERT_EQ(events(ep).size(), 1u);

  // Escape FF with FF_DL <= 4095 is ignored; so is an FF shorter than a single frame could carry.
  ff[4] = 0x0F;
  ff[5] = 0xFF;
  ep.on_frame(peer_frame(ff, true), 5);
  std::vector<uint8_t> small_ff(64, 0);
  small_ff[0] = 0x10;
  small_ff[1] = 62;  // fits an FD SF
  ep.on_frame(peer_frame(small_ff, true), 5);
  std::vector<uint8_t> short_ff = {0x10, 0x20, 0, 0, 0};
  ep.on_frame(peer_frame(short_ff, false), 5);
  ep.step(5, port);
  EXPECT_TRUE(port.take().empty());
  EXPECT_TRUE(events(ep).empty());
}

TEST(IsoTpReceiver, ConsecutiveFrameOfTheWrongLengthAborts) {
  Endpoint<1, 8192> ep(kUs, Config{});
  FakePort port;
  std::vector<uint8_t> ff(64, 0);
  ff[0] = 0x10;
  ff[1] = 200;
  ep.on_frame(peer_frame(ff, true), 0);
  ep.step(0, port);
  port.take();
  std::vector<uint8_t> cf(32, 0);  // RX_DL is 64 and more than 63 bytes remain
  cf[0] = 0x21;
  ep.on_frame(peer_frame(cf, true), 1);
  ep.step(1, port);
  auto ev = events(ep);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].result, NResult::kError);
  EXPECT_TRUE(port.take().empty());
}

TEST(IsoTpEndpoint, IgnoresFramesThatAreNotForIt) {
  Endpoint<2, 256> ep(kUs, classic());
  const uint8_t sf[8] = {0x03, 1, 2, 3, 0xCC, 0xCC, 0xCC, 0xCC};
  EXPECT_FALSE(ep.on_frame(can::make_frame(isotp_id(5, 0), sf, 8, false), 0));  // other destination
  EXPECT_FALSE(ep.on_frame(can::make_frame(isotp_id(kUs, kUs), sf, 8, false), 0));  // our own echo
  EXPECT_FALSE(ep.on_frame(can::make_frame(make_id(Priority::kBulk, 0, MsgType::kHeartbeat, kUs, 0), sf, 8,
                                           false), 0));
  can::Frame std_id = can::make_frame(0x123, sf, 8, false);
  std_id.can_id = 0x123;
  EXPECT_FALSE(ep.on_frame(std_id, 0));
  // A CF or FC from a peer we never talked to binds nothing.
  const uint8_t cf[8] = {0x21};
  EXPECT_TRUE(ep.on_frame(can::make_frame(isotp_id(kUs, 7), cf, 8, false), 0));
  const uint8_t fc[3] = {0x30, 0, 0};
  EXPECT_TRUE(ep.on_frame(can::make_frame(isotp_id(kUs, 8), fc, 3, false), 0));
  EXPECT_EQ(ep.counters().frames_ignored, 2u);
  EXPECT_EQ(ep.counters().no_peer_slot, 0u);
  // Two peers fit, a third does not.
  EXPECT_TRUE(ep.on_frame(can::make_frame(isotp_id(kUs, 2), sf, 8, false), 0));
  EXPECT_TRUE(ep.on_frame(can::make_frame(isotp_id(kUs, 3), sf, 8, false), 0));
  EXPECT_TRUE(ep.on_frame(can::make_frame(isotp_id(kUs, 4), sf, 8, false), 0));
  EXPECT_EQ(ep.counters().no_peer_slot, 1u);
  FakePort port;
  ep.step(0, port);
  RxMessage m;
  ASSERT_TRUE(ep.next_message(m));
  const NodeId first = m.peer;
  ep.release(first);
  ASSERT_TRUE(ep.next_message(m));
  EXPECT_NE(m.peer, first);
}

// ---------------------------------------------------------------------------------------------
// Two endpoints over a lossless bus: random sizes, both directions at once, several peers.

struct Bus {
  // Delivers every sent frame to every endpoint (as a CAN bus would), in order.
  template <typename... E>
  void deliver(FakePort& port, TimeUs now, E&... eps) {
    for (const can::Frame& f : port.take()) (eps.on_frame(f, now), ...);
  }
};

TEST(IsoTpEndpoint, RandomTransfersBothWaysClassicAndFd) {
  for (uint8_t dl : {uint8_t{8}, uint8_t{16}, uint8_t{64}}) {
    std::mt19937 rng(dl);
    Config c;
    c.tx_dl = dl;
    c.block_size = static_cast<uint8_t>(rng() % 5);
    c.st_min = static_cast<uint8_t>(rng() % 3);
    Endpoint<2, 6000> server(kServerNode, c);
    Endpoint<1, 6000> a1(1, c), a2(2, c);
    FakePort port;
    Bus bus;
    TimeUs now = 0;
    for (int round = 0; round < 30; ++round) {
      std::vector<uint8_t> up1(1 + rng() % 5000), up2(1 + rng() % 5000), down(1 + rng() % 2000);
      for (auto* v : {&up1, &up2, &down})
        for (auto& b : *v) b = static_cast<uint8_t>(rng());
      ASSERT_EQ(a1.send(kServerNode, up1.data(), up1.size(), now), Status::kOk);
      ASSERT_EQ(a2.send(kServerNode, up2.data(), up2.size(), now), Status::kOk);
      ASSERT_EQ(server.send(1, down.data(), down.size(), now), Status::kOk);
      int got = 0;
      for (int iter = 0; iter < 100000 && got < 3; ++iter) {
        server.step(now, port);
        a1.step(now, port);
        a2.step(now, port);
        bus.deliver(port, now, server, a1, a2);
        RxMessage m;
        while (server.next_message(m)) {
          const auto& want = m.peer == 1 ? up1 : up2;
          ASSERT_EQ(std::vector<uint8_t>(m.data, m.data + m.size), want);
          server.release(m.peer);
          ++got;
        }
        if (a1.next_message(m)) {
          ASSERT_EQ(std::vector<uint8_t>(m.data, m.data + m.size), down);
          a1.release(m.peer);
          ++got;
        }
        now += 100;
      }
      ASSERT_EQ(got, 3) << "round " << round << " dl " << int(dl);
      for (auto* ep : std::initializer_list<EndpointBase*>{&server, &a1, &a2}) ep->step(now, port);
      ASSERT_TRUE(port.take().empty());
      for (auto* ep : std::initializer_list<EndpointBase*>{&server, &a1, &a2}) {
        Event e;
        while (ep->poll_event(e)) ASSERT_EQ(e.result, NResult::kOk) << to_string(e.result);
      }
    }
    EXPECT_EQ(server.counters().messages_received, 60u);
    EXPECT_EQ(server.counters().messages_sent, 30u);
  }
}

TEST(IsoTpEndpoint, SlowReaderLosesNothing) {
  // The agent sends chunks back to back; the server takes a message only every 30 ms, so each next FF
  // meets a held buffer: FC WAIT, then CTS after release. Nothing may be lost or reordered.
  Config c;
  c.wait_interval_us = 20 * kMs;
  Endpoint<1, 4096> server(kServerNode, c);
  Endpoint<1, 4096> agent(1, c);
  FakePort port;
  Bus bus;
  std::vector<std::vector<uint8_t>> sent;
  std::vector<std::vector<uint8_t>> got;
  std::mt19937 rng(5);
  TimeUs now = 0, next_take = 0;
  int waits = 0;
  while (got.size() < 10 && now < 10'000 * kMs) {
    if (sent.size() < 10 && !agent.tx_busy(kServerNode)) {
      std::vector<uint8_t> m(100 + rng() % 3000);
      for (auto& b : m) b = static_cast<uint8_t>(rng());
      ASSERT_EQ(agent.send(kServerNode, m.data(), m.size(), now), Status::kOk);
      sent.push_back(m);
    }
    agent.step(now, port);
    server.step(now, port);
    for (const can::Frame& f : port.sent)
      if (f.data[0] == 0x31) ++waits;
    bus.deliver(port, now, server, agent);
    RxMessage m;
    if (now >= next_take && server.next_message(m)) {
      got.emplace_back(m.data, m.data + m.size);
      server.release(m.peer);
      next_take = now + 30 * kMs;
    }
    now += 500;
  }
  ASSERT_EQ(got.size(), 10u);
  EXPECT_EQ(got, sent);
  EXPECT_GT(waits, 0) << "the test must exercise FC WAIT";
  for (auto* ep : std::initializer_list<EndpointBase*>{&server, &agent}) {
    Event e;
    while (ep->poll_event(e)) EXPECT_EQ(e.result, NResult::kOk) << to_string(e.result);
  }
}

}  // namespace
}  // namespace muitare::protocol::isotp
