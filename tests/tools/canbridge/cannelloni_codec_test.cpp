// The cannelloni wire format, checked byte by byte against hand-built datagrams (cannelloni's
// doc/udp_format.md, format version 2, and doc/tcp_protocol.md, version 1), and hostile input.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "shared/bus/frame_check.hpp"
#include "tools/canbridge/cannelloni_codec.hpp"
#include "tools/canbridge/frame_queue.hpp"

namespace muitare::canbridge {
namespace {

using Bytes = std::vector<uint8_t>;

can::Frame classic(uint32_t can_id, std::initializer_list<uint8_t> data) {
  can::Frame f{};
  f.can_id = can_id;
  f.len = static_cast<uint8_t>(data.size());
  std::copy(data.begin(), data.end(), f.data);
  return f;
}

// Two frames as cannelloni writes them: a classic 11-bit frame 0x123 [DE AD BE EF] and a CAN FD
// 29-bit frame 0x1F334455 with BRS and 12 bytes 00..0B; sequence number 0x2A.
const Bytes kHandBuilt = {
    0x02, 0x00, 0x2A, 0x00, 0x02,                    // version 2, DATA, seq 42, count 2 (big-endian)
    0x00, 0x00, 0x01, 0x23, 0x04,                    // can_id 0x123, len 4 (no FD bit)
    0xDE, 0xAD, 0xBE, 0xEF,                          // data
    0x9F, 0x33, 0x44, 0x55, 0x8C, 0x01,              // can_id 0x1F334455 | EFF, len 12 | 0x80, flags BRS
    0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, 0x09, 0x0A, 0x0B,
};

TEST(CannelloniCodec, DecodesAHandBuiltDatagram) {
  std::vector<can::Frame> out(8);
  const DatagramResult r = decode_datagram(kHandBuilt.data(), kHandBuilt.size(), out.data(), out.size());
  ASSERT_EQ(r.error, DecodeError::kNone);
  EXPECT_EQ(r.sequence, 0x2A);
  ASSERT_EQ(r.count, 2);
  EXPECT_EQ(out[0].can_id, 0x123u);
  EXPECT_EQ(out[0].len, 4);
  EXPECT_FALSE(can::is_fd(out[0]));
  EXPECT_EQ(out[0].data[0], 0xDE);
  EXPECT_EQ(out[0].data[3], 0xEF);
  EXPECT_EQ(out[1].can_id, 0x1F334455u | CAN_EFF_FLAG);
  EXPECT_EQ(out[1].len, 12);
  EXPECT_TRUE(can::is_fd(out[1]));
  EXPECT_EQ(out[1].flags, CANFD_FDF | CANFD_BRS);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(out[1].data[i], i);
  EXPECT_TRUE(bus::frame_is_valid(out[0]));
  EXPECT_TRUE(bus::frame_is_valid(out[1]));
}

TEST(CannelloniCodec, EncodesByteForByte) {
  uint8_t buffer[kDefaultMaxDatagram];
  DatagramBuilder b(buffer, sizeof(buffer));
  b.reset(0x2A);
  ASSERT_TRUE(b.add(classic(0x123, {0xDE, 0xAD, 0xBE, 0xEF})));
  can::Frame fd{};
  fd.can_id = 0x1F334455u | CAN_EFF_FLAG;
  fd.len = 12;
  // The FD flags byte is the frame's flags as Linux has them (CANFD_FDF included), as cannelloni
  // copies canfd_frame.flags; the hand-built datagram above has BRS only (both decode the same).
  fd.flags = CANFD_FDF | CANFD_BRS;
  for (int i = 0; i < 12; ++i) fd.data[i] = static_cast<uint8_t>(i);
  ASSERT_TRUE(b.add(fd));
  Bytes expected = kHandBuilt;
  expected[19] = CANFD_BRS | CANFD_FDF;
  ASSERT_EQ(b.size(), expected.size());
  EXPECT_EQ(Bytes(b.data(), b.data() + b.size()), expected);
}

TEST(CannelloniCodec, RemoteFramesCarryTheirDlcButNoData) {
  uint8_t buffer[64];
  DatagramBuilder b(buffer, sizeof(buffer));
  b.reset(7);
  can::Frame rtr{};
  rtr.can_id = 0x7FF | CAN_RTR_FLAG;
  rtr.len = 3;
  ASSERT_TRUE(b.add(rtr));
  const Bytes expected = {0x02, 0x00, 0x07, 0x00, 0x01, 0x40, 0x00, 0x07, 0xFF, 0x03};
  EXPECT_EQ(Bytes(b.data(), b.data() + b.size()), expected);
  can::Frame out[1];
  const DatagramResult r = decode_datagram(b.data(), b.size(), out, 1);
  ASSERT_EQ(r.error, DecodeError::kNone);
  EXPECT_EQ(out[0].can_id, rtr.can_id);
  EXPECT_EQ(out[0].len, 3);
}

TEST(CannelloniCodec, AFullDatagramRefusesTheNextFrame) {
  uint8_t buffer[kDefaultMaxDatagram];
  DatagramBuilder b(buffer, sizeof(buffer));
  can::Frame fd{};
  fd.can_id = 0x100;
  fd.len = 64;
  fd.flags = CANFD_FDF;
  int n = 0;
  while (b.add(fd)) ++n;
  EXPECT_EQ(n, static_cast<int>((kDefaultMaxDatagram - kHeaderSize) / 70));  // 20 frames of 70 bytes
  EXPECT_LE(b.size(), kDefaultMaxDatagram);
  EXPECT_EQ(b.count(), n);
}

TEST(CannelloniCodec, RoundTripsRandomFrames) {
  std::mt19937 rng(17);
  uint8_t buffer[kMaxDatagram];
  std::vector<can::Frame> out(kMaxFramesPerDatagram);
  for (int round = 0; round < 200; ++round) {
    DatagramBuilder b(buffer, kDefaultMaxDatagram);
    b.reset(static_cast<uint8_t>(round));
    std::vector<can::Frame> in;
    for (;;) {
      can::Frame f{};
      const bool ext = rng() & 1, fd = rng() & 1, rtr = !fd && (rng() % 8 == 0);
      f.can_id = ext ? ((rng() & CAN_EFF_MASK) | CAN_EFF_FLAG) : (rng() & CAN_SFF_MASK);
      if (rtr) f.can_id |= CAN_RTR_FLAG;
      f.len = fd ? can::fd_round_up(rng() % 65) : static_cast<uint8_t>(rng() % 9);
      if (fd) f.flags = static_cast<uint8_t>(CANFD_FDF | (rng() & (CANFD_BRS | CANFD_ESI)));
      if (!rtr)
        for (int i = 0; i < f.len; ++i) f.data[i] = static_cast<uint8_t>(rng());
      if (!b.add(f)) break;
      in.push_back(f);
    }
    const DatagramResult r = decode_datagram(b.data(), b.size(), out.data(), out.size());
    ASSERT_EQ(r.error, DecodeError::kNone);
    ASSERT_EQ(r.count, in.size());
    for (size_t i = 0; i < in.size(); ++i) ASSERT_EQ(std::memcmp(&in[i], &out[i], sizeof(can::Frame)), 0) << i;
  }
}

DecodeError decode_error(const Bytes& d) {
  std::vector<can::Frame> out(kMaxFramesPerDatagram);
  return decode_datagram(d.data(), d.size(), out.data(), out.size()).error;
}

TEST(CannelloniCodec, RejectsMalformedDatagrams) {
  EXPECT_EQ(decode_error({}), DecodeError::kTruncatedHeader);
  EXPECT_EQ(decode_error({0x02, 0x00, 0x00, 0x00}), DecodeError::kTruncatedHeader);
  Bytes d = kHandBuilt;
  d[0] = 0x01;
  EXPECT_EQ(decode_error(d), DecodeError::kWrongVersion);
  d = kHandBuilt;
  d[1] = 0x01;  // ACK
  EXPECT_EQ(decode_error(d), DecodeError::kWrongOpCode);
  d = kHandBuilt;
  d[4] = 3;  // count 3, two frames present
  EXPECT_EQ(decode_error(d), DecodeError::kTruncatedFrame);
  d = kHandBuilt;
  d[3] = 0xFF;  // count 65282: more than the bytes could ever hold
  EXPECT_EQ(decode_error(d), DecodeError::kTruncatedFrame);
  d = kHandBuilt;
  d.pop_back();  // last data byte missing
  EXPECT_EQ(decode_error(d), DecodeError::kTruncatedFrame);
  d = kHandBuilt;
  d.resize(17);  // second frame cut inside its can_id
  EXPECT_EQ(decode_error(d), DecodeError::kTruncatedFrame);
  d = kHandBuilt;
  d[18] = 0x80 | 65;  // CAN FD length 65 (> 64)
  EXPECT_EQ(decode_error(d), DecodeError::kBadLength);
  d = kHandBuilt;
  d[18] = 0x80 | 0x7F;  // CAN FD length 127
  EXPECT_EQ(decode_error(d), DecodeError::kBadLength);
  d = kHandBuilt;
  d[18] = 0x80 | 13;  // not a CAN FD length
  EXPECT_EQ(decode_error(d), DecodeError::kBadLength);
  d = kHandBuilt;
  d[9] = 9;  // classic length 9
  EXPECT_EQ(decode_error(d), DecodeError::kBadLength);
  d = kHandBuilt;
  d[14] |= 0x40;  // RTR on a CAN FD frame
  EXPECT_EQ(decode_error(d), DecodeError::kBadLength);
  d = kHandBuilt;
  d[5] = 0x20;  // error-frame flag
  EXPECT_EQ(decode_error(d), DecodeError::kBadIdentifier);
  d = kHandBuilt;
  d[7] = 0x08;  // 11-bit identifier 0x823
  EXPECT_EQ(decode_error(d), DecodeError::kBadIdentifier);
  d = kHandBuilt;
  d.push_back(0);
  EXPECT_EQ(decode_error(d), DecodeError::kTrailingBytes);
  // More frames than the caller holds.
  can::Frame one[1];
  EXPECT_EQ(decode_datagram(kHandBuilt.data(), kHandBuilt.size(), one, 1).error, DecodeError::kTooManyFrames);
}

TEST(CannelloniCodec, AnEmptyDatagramIsWellFormed) {
  EXPECT_EQ(decode_error({0x02, 0x00, 0x05, 0x00, 0x00}), DecodeError::kNone);
}

TEST(CannelloniCodec, RandomBytesNeverYieldAnInvalidFrame) {
  std::mt19937 rng(4242);
  std::vector<can::Frame> out(kMaxFramesPerDatagram);
  int accepted = 0;
  for (int i = 0; i < 20000; ++i) {
    Bytes d(rng() % 200);
    for (auto& b : d) b = static_cast<uint8_t>(rng());
    if (i % 2 == 0 && d.size() >= 5) {  // half of them with a plausible header, to reach the frame parser
      d[0] = 2;
      d[1] = 0;
      d[3] = 0;
      d[4] = static_cast<uint8_t>(rng() % 4);
    }
    const DatagramResult r = decode_datagram(d.data(), d.size(), out.data(), out.size());
    if (r.error != DecodeError::kNone) continue;
    ++accepted;
    for (uint16_t k = 0; k < r.count; ++k) ASSERT_TRUE(bus::frame_is_valid(out[k]));
  }
  EXPECT_GT(accepted, 0);  // the plausible headers do reach the frame parser
}

Bytes tcp_stream(const std::vector<can::Frame>& frames) {
  Bytes s(kTcpHello, kTcpHello + kTcpHelloSize);
  for (const can::Frame& f : frames) {
    uint8_t buf[kMaxEncodedFrame];
    const size_t n = encode_frame(f, buf);
    s.insert(s.end(), buf, buf + n);
  }
  return s;
}

TEST(TcpStreamDecoder, DecodesAStreamSplitAnywhere) {
  can::Frame fd{};
  fd.can_id = 0x1F334455u | CAN_EFF_FLAG;
  fd.len = 64;
  fd.flags = CANFD_FDF | CANFD_BRS;
  for (int i = 0; i < 64; ++i) fd.data[i] = static_cast<uint8_t>(i * 3);
  can::Frame rtr{};
  rtr.can_id = 0x12 | CAN_RTR_FLAG;
  rtr.len = 2;
  const std::vector<can::Frame> frames = {classic(0x123, {1, 2, 3}), fd, rtr, classic(0x7FF, {})};
  const Bytes s = tcp_stream(frames);
  EXPECT_EQ(Bytes(s.begin(), s.begin() + 12), Bytes({'C', 'A', 'N', 'N', 'E', 'L', 'L', 'O', 'N', 'I', 'v', '1'}));
  for (size_t chunk = 1; chunk <= s.size(); ++chunk) {
    TcpStreamDecoder dec;
    std::vector<can::Frame> got;
    for (size_t at = 0; at < s.size(); at += chunk) {
      const size_t n = std::min(chunk, s.size() - at);
      size_t off = 0;
      while (off < n) {
        size_t used = 0;
        can::Frame f{};
        const auto r = dec.feed(s.data() + at + off, n - off, used, f);
        off += used;
        ASSERT_NE(r, TcpStreamDecoder::Feed::kError) << to_string(dec.error());
        if (r == TcpStreamDecoder::Feed::kFrame) got.push_back(f);
        if (r == TcpStreamDecoder::Feed::kNeedMore) break;
      }
    }
    ASSERT_EQ(got.size(), frames.size()) << "chunk " << chunk;
    for (size_t i = 0; i < frames.size(); ++i) ASSERT_EQ(std::memcmp(&got[i], &frames[i], sizeof(can::Frame)), 0);
  }
}

TEST(TcpStreamDecoder, RejectsABadHelloAndABadLength) {
  TcpStreamDecoder dec;
  const char* bad = "CANNELLONIv2";
  size_t used = 0;
  can::Frame f{};
  EXPECT_EQ(dec.feed(reinterpret_cast<const uint8_t*>(bad), 12, used, f), TcpStreamDecoder::Feed::kError);
  EXPECT_EQ(dec.error(), DecodeError::kBadHello);
  EXPECT_EQ(dec.feed(reinterpret_cast<const uint8_t*>(bad), 12, used, f), TcpStreamDecoder::Feed::kError);  // stays
  dec.reset();
  Bytes s = tcp_stream({});
  const Bytes frame = {0x00, 0x00, 0x01, 0x00, 0x80 | 65, 0x00};
  s.insert(s.end(), frame.begin(), frame.end());
  EXPECT_EQ(dec.feed(s.data(), s.size(), used, f), TcpStreamDecoder::Feed::kError);
  EXPECT_EQ(dec.error(), DecodeError::kBadLength);
}

TEST(FrameQueue, RefusesAndCountsWhenFull) {
  FrameQueue q(3);
  can::Frame f = classic(1, {});
  for (int i = 0; i < 5; ++i) {
    f.can_id = static_cast<canid_t>(i);
    q.push(f, static_cast<TimeUs>(i));
  }
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(q.dropped(), 2u);
  EXPECT_EQ(q.front().frame.can_id, 0u);  // the oldest stay, the newest were refused
  q.pop();
  EXPECT_EQ(q.front().frame.can_id, 1u);
  EXPECT_EQ(q.clear(), 2u);
  EXPECT_TRUE(q.empty());
}

}  // namespace
}  // namespace muitare::canbridge
