// Fuzz target: every single-frame decoder, the keyframe stream frames and describe_frame. Input: 4 bytes identifier (little-endian,
// flags included), 1 byte length, 1 byte FD flags, then data. Property: what decodes re-encodes to the
// same frame (identifier and bytes), and describe_frame stays inside its buffer.
#include <cstring>

#include "shared/protocol/keyframe_stream.hpp"
#include "shared/protocol/messages.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace muitare;
using namespace muitare::protocol;

namespace {

template <typename M>
void round_trip(const can::Frame& f) {
  M m;
  if (decode(f, m) != Status::kOk) return;
  const CanId id = parse_id(f.can_id & CAN_EFF_MASK);
  const can::Frame g = encode(m, id.src, id.dst);
  FUZZ_CHECK(g.len == f.len);
  FUZZ_CHECK(std::memcmp(g.data, f.data, f.len) == 0);
  // The identifier matches except for the priority, which decode does not check.
  FUZZ_CHECK(((g.can_id ^ f.can_id) & ~(0x7u << 26)) == 0);
}

// A stream frame that decodes re-encodes to the same identifier and bytes.
void stream_round_trip(const can::Frame& f) {
  KeyframeStreamFrame m;
  if (decode_keyframe_stream(f, m) != Status::kOk) return;
  const KeyframeChunkHeader& h = m.chunk.header;
  Result<can::Frame> g = Status::kInvalidArgument;
  if (m.head) {
    g = encode_keyframe_head(h, m.total_points);
  } else {
    int16_t xyz[3 * kStreamPointsPerFrame];
    for (size_t i = 0; i < 3 * m.chunk.point_count; ++i) std::memcpy(&xyz[i], m.chunk.points + 2 * i, 2);
    g = encode_keyframe_data(h.agent, h.session, h.keyframe_id, h.chunk_index, xyz, m.chunk.point_count);
  }
  FUZZ_CHECK(g.ok());
  FUZZ_CHECK(g->len == f.len && std::memcmp(g->data, f.data, f.len) == 0);
  FUZZ_CHECK(((g->can_id ^ f.can_id) & ~(0x7u << 26)) == 0);
}

}  // namespace

std::vector<fuzz::Bytes> fuzz::seeds() {
  std::vector<Bytes> out;
  auto add = [&out](const can::Frame& f) {
    Bytes b(6 + f.len);
    std::memcpy(b.data(), &f.can_id, 4);
    b[4] = f.len;
    b[5] = f.flags;
    std::memcpy(b.data() + 6, f.data, f.len);
    out.push_back(b);
  };
  Heartbeat h;
  h.session = 3;
  add(encode(h, 1, 0));
  add(encode(OdometryPose{1, 2, 0.5f, 1, 77}, 1, 0));
  add(encode(Ack{}, 1, 0));
  add(encode(ControlCommand{Command::kEmergencyStop, 1, 2}, 0, kBroadcast));
  add(encode(VelocityCommand{0.5f, 0.1f, 3, 100, false}, 1, 0x41));
  add(encode(WheelOdometry{0.5f, 0.1f, 3, 4, 1}, 0x41, 1));
  add(encode(DriveStatus{DriveState::kRunning, 0, 1, 24000}, 0x41, 1));
  add(encode(Attitude{0.05f, -0.1f, 0.2f, 1234}, 0x41, 1));
  add(encode(KeyframeAck{7, 42, 0x5F, 1}, 0, 1));
  KeyframeChunkHeader kh;
  kh.agent = 2;
  kh.session = 5;
  kh.keyframe_id = 9;
  kh.chunk_count = 3;
  add(*encode_keyframe_head(kh, 12));
  const int16_t xyz[6] = {1, -2, 300, 32767, -32767, 0};
  add(*encode_keyframe_data(2, 5, 9, 1, xyz, 2));
  return out;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 6) return 0;
  can::Frame f{};
  std::memcpy(&f.can_id, data, 4);
  f.len = data[4];
  f.flags = data[5];
  const size_t n = size - 6 < sizeof f.data ? size - 6 : sizeof f.data;
  std::memcpy(f.data, data + 6, n);
  round_trip<Heartbeat>(f);
  round_trip<OdometryPose>(f);
  round_trip<Ack>(f);
  round_trip<ControlCommand>(f);
  round_trip<VelocityCommand>(f);
  round_trip<WheelOdometry>(f);
  round_trip<DriveStatus>(f);
  round_trip<Attitude>(f);
  round_trip<KeyframeAck>(f);
  stream_round_trip(f);
  char text[128];
  std::memset(text, 'X', sizeof text);
  const size_t len = describe_frame(f, text, 100);
  FUZZ_CHECK(len < 100 && text[len] == '\0' && text[100] == 'X');
  return 0;
}
