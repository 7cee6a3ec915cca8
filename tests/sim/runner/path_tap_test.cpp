// PathTap on hand-built ISO-TP frames (CAN FD, normal fixed addressing): it reads each path's header
// as the agent receives it, says "stop here", and a corrupted path fails the path decoder's CRC.
#include "sim/runner/path_tap.hpp"

#include <gtest/gtest.h>

#include <deque>
#include <vector>

#include "shared/protocol/path_codec.hpp"

namespace muitare::sim {
namespace {

class QueuePort final : public can::Port {
 public:
  can::SendResult send(const can::Frame&, TimeUs) override { return can::SendResult::kSent; }
  can::ReceiveResult receive(can::Frame& out, TimeUs* ts) override {
    if (frames.empty()) return can::ReceiveResult::kEmpty;
    out = frames.front();
    frames.pop_front();
    if (ts != nullptr) *ts = 1000;
    return can::ReceiveResult::kFrame;
  }
  const can::PortCounters& counters() const override { return c_; }
  std::deque<can::Frame> frames;

 private:
  can::PortCounters c_;
};

std::vector<uint8_t> encoded(uint32_t seq, uint16_t waypoints, uint8_t flags = 0) {
  protocol::Path p;
  p.agent = 1;
  p.session = 1;
  p.sequence = seq;
  p.flags = flags;
  p.waypoint_count = waypoints;
  for (uint16_t i = 0; i < waypoints; ++i) p.waypoints[i] = {1.0f * i, 2.0f, 0.0f, 0};
  std::vector<uint8_t> out(protocol::kMaxPathBytes);
  auto n = protocol::encode_path(p, out.data(), out.size());
  EXPECT_TRUE(n.ok());
  out.resize(n.value());
  return out;
}

// The frames of one ISO-TP message from the server (node 0) to agent 1, CAN FD TX_DL 64.
std::vector<can::Frame> segment(const std::vector<uint8_t>& msg) {
  const uint32_t id = protocol::isotp_id(1, 0);
  std::vector<can::Frame> frames;
  uint8_t d[64] = {};
  if (msg.size() <= 62) {
    const size_t dl = can::fd_round_up(msg.size() + 2);
    d[0] = 0x00;
    d[1] = static_cast<uint8_t>(msg.size());
    std::copy(msg.begin(), msg.end(), d + 2);
    frames.push_back(can::make_frame(id, d, static_cast<uint8_t>(dl), true));
    return frames;
  }
  d[0] = static_cast<uint8_t>(0x10 | (msg.size() >> 8));
  d[1] = static_cast<uint8_t>(msg.size() & 0xFF);
  std::copy(msg.begin(), msg.begin() + 62, d + 2);
  frames.push_back(can::make_frame(id, d, 64, true));
  size_t at = 62;
  for (uint8_t sn = 1; at < msg.size(); sn = static_cast<uint8_t>((sn + 1) & 0x0F)) {
    const size_t n = std::min<size_t>(63, msg.size() - at);
    std::fill(d, d + 64, 0xCC);
    d[0] = static_cast<uint8_t>(0x20 | sn);
    std::copy(msg.begin() + static_cast<long>(at), msg.begin() + static_cast<long>(at + n), d + 1);
    frames.push_back(can::make_frame(id, d, can::fd_round_up(n + 1), true));
    at += n;
  }
  return frames;
}

// What the receiver reassembles from the frames the tap passed on.
std::vector<uint8_t> reassemble(const std::vector<can::Frame>& frames) {
  std::vector<uint8_t> out;
  size_t total = 0;
  for (const auto& f : frames) {
    const uint8_t pci = f.data[0] >> 4;
    if (pci == 0) {
      return std::vector<uint8_t>(f.data + 2, f.data + 2 + f.data[1]);
    } else if (pci == 1) {
      total = static_cast<size_t>(f.data[0] & 0x0F) << 8 | f.data[1];
      out.assign(f.data + 2, f.data + 64);
    } else {
      const size_t n = std::min<size_t>(f.len - 1u, total - out.size());
      out.insert(out.end(), f.data + 1, f.data + 1 + n);
    }
  }
  return out;
}

std::vector<can::Frame> pass(PathTap& tap, QueuePort& inner, const std::vector<can::Frame>& frames) {
  for (const auto& f : frames) inner.frames.push_back(f);
  std::vector<can::Frame> got;
  can::Frame f{};
  while (tap.receive(f, nullptr) == can::ReceiveResult::kFrame) got.push_back(f);
  return got;
}

TEST(PathTap, ReadsTheHeaderOfEveryPathAsTheAgentGetsIt) {
  QueuePort inner;
  PathTap tap(inner, 1, 0, 0.0, 7);
  EXPECT_FALSE(tap.has_path());
  const auto small = encoded(41, 1);
  auto got = pass(tap, inner, segment(small));
  ASSERT_TRUE(tap.has_path());
  EXPECT_EQ(tap.last_sequence(), 41u);
  EXPECT_FALSE(tap.last_was_stop());
  EXPECT_EQ(reassemble(got), small) << "without corruption the frames pass unchanged";

  const auto big = encoded(42, 20);  // 296 bytes: FF + 4 CF
  got = pass(tap, inner, segment(big));
  EXPECT_EQ(got.size(), 5u);
  EXPECT_EQ(tap.last_sequence(), 42u);
  EXPECT_EQ(reassemble(got), big);

  pass(tap, inner, segment(encoded(43, 0, protocol::kPathFinal)));
  EXPECT_EQ(tap.last_sequence(), 43u);
  EXPECT_TRUE(tap.last_was_stop()) << "kPathFinal with no waypoints: stop here";
  EXPECT_EQ(tap.tap_counters().paths_seen, 3u);
  EXPECT_EQ(tap.tap_counters().messages_started, 3u);
  EXPECT_EQ(tap.tap_counters().frames_started, 7u) << "1 + 5 + 1 frames";
  EXPECT_EQ(tap.tap_counters().paths_corrupted, 0u);
}

TEST(PathTap, OtherTrafficIsLeftAlone) {
  QueuePort inner;
  PathTap tap(inner, 1, 0, 1.0, 7);
  // The same message addressed to agent 2, and agent 1's own flow control: not watched, not changed.
  auto frames = segment(encoded(5, 20));
  for (auto& f : frames) f.can_id = protocol::isotp_id(2, 0) | CAN_EFF_FLAG;
  const auto got = pass(tap, inner, frames);
  for (size_t i = 0; i < got.size(); ++i) EXPECT_EQ(std::memcmp(got[i].data, frames[i].data, 64), 0);
  EXPECT_FALSE(tap.has_path());
  EXPECT_EQ(tap.tap_counters().frames_corrupted, 0u);
}

TEST(PathTap, ACorruptedPathFailsTheCrcAndIsRecordedBySequence) {
  QueuePort inner;
  PathTap tap(inner, 1, 0, 1.0, 7);  // every frame gets one changed byte
  for (uint32_t seq = 100; seq < 140; ++seq) {
    const auto msg = encoded(seq, static_cast<uint16_t>(1 + seq % 40));
    const auto got = pass(tap, inner, segment(msg));
    const auto bytes = reassemble(got);
    ASSERT_EQ(bytes.size(), msg.size());
    EXPECT_NE(bytes, msg);
    EXPECT_TRUE(std::equal(msg.begin(), msg.begin() + 12, bytes.begin())) << "the header is never changed";
    protocol::Path decoded;
    EXPECT_EQ(protocol::decode_path(bytes.data(), bytes.size(), decoded), Status::kBadCrc) << seq;
    EXPECT_TRUE(tap.corrupted(seq));
    EXPECT_EQ(tap.last_sequence(), seq);
  }
  EXPECT_EQ(tap.tap_counters().paths_corrupted, 40u);
  EXPECT_FALSE(tap.corrupted(99));
  tap.forget_paths();
  EXPECT_FALSE(tap.corrupted(100));
  EXPECT_FALSE(tap.has_path());
}

TEST(PathTap, MalformedFramesDoNotConfuseIt) {
  QueuePort inner;
  PathTap tap(inner, 1, 0, 0.5, 9);
  const uint32_t id = protocol::isotp_id(1, 0);
  uint8_t d[64] = {};
  std::vector<can::Frame> junk;
  junk.push_back(can::make_frame(id, d, 0, true));             // empty
  d[0] = 0x00;
  d[1] = 200;
  junk.push_back(can::make_frame(id, d, 12, true));            // SF_DL beyond the frame
  d[0] = 0x21;
  junk.push_back(can::make_frame(id, d, 64, true));            // CF without an FF
  d[0] = 0x10;
  d[1] = 0;
  junk.push_back(can::make_frame(id, d, 4, true));             // FF too short
  d[0] = 0x05;
  d[1] = 0x07;                                                 // an SF of 5 bytes, not a path
  junk.push_back(can::make_frame(id, d, 8, false));
  pass(tap, inner, junk);
  EXPECT_FALSE(tap.has_path());
  // A real path after the junk is still read.
  pass(tap, inner, segment(encoded(7, 3)));
  EXPECT_EQ(tap.last_sequence(), 7u);
}

}  // namespace
}  // namespace muitare::sim
