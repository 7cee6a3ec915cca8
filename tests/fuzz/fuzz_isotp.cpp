// Fuzz target: the ISO-TP endpoint as a receiver (and sender) of arbitrary frame sequences.
// The input is a small program: a configuration, then operations (deliver a frame from a peer, let
// time pass, step, start a send, take a message, make the port refuse). Properties: nothing crashes,
// every frame we send is ours and well formed, no step sends more frames than a message can need,
// completed messages fit the buffer, every event names a real N_Result.
#include <cstring>

#include "shared/protocol/isotp.hpp"
#include "tests/fuzz/fuzz_support.hpp"

using namespace muitare;
using namespace muitare::protocol;
using namespace muitare::protocol::isotp;

namespace {

constexpr size_t kBuffer = 300;
constexpr NodeId kSelf = 1;
constexpr NodeId kPeers[] = {0, 2, 5};

class CheckingPort final : public can::Port {
 public:
  explicit CheckingPort(uint8_t tx_dl) : tx_dl_(tx_dl) {}
  can::SendResult send(const can::Frame& f, TimeUs) override {
    if (refuse) return can::SendResult::kNoSpace;
    const CanId id = parse_id(can::raw_id(f));
    FUZZ_CHECK(can::is_extended(f));
    FUZZ_CHECK(id.type == MsgType::kIsoTpPhysical && id.src == kSelf && id.priority == Priority::kBulk);
    FUZZ_CHECK(id.dst == 0 || id.dst == 2 || id.dst == 5);
    FUZZ_CHECK(f.len >= 1 && f.len <= tx_dl_ && (f.len <= 8 || can::valid_fd_len(f.len)));
    FUZZ_CHECK((f.data[0] >> 4) <= 3);
    ++sent_in_step;
    return can::SendResult::kSent;
  }
  can::ReceiveResult receive(can::Frame&, TimeUs*) override { return can::ReceiveResult::kEmpty; }
  const can::PortCounters& counters() const override { return counters_; }
  bool refuse = false;
  size_t sent_in_step = 0;

 private:
  uint8_t tx_dl_;
  can::PortCounters counters_;
};

struct Reader {
  const uint8_t* p;
  size_t n;
  bool more() const { return n > 0; }
  uint8_t next() {
    if (n == 0) return 0;
    --n;
    return *p++;
  }
};

}  // namespace

std::vector<fuzz::Bytes> fuzz::seeds() {
  // Config (classic, BS 2), then: FF of 20 bytes from node 0, step, two CFs, step, take.
  Bytes classic = {0, 2, 0, 1,
                   0, 0, 8, 0x10, 20, 1, 2, 3, 4, 5, 6, 2,
                   0, 0, 8, 0x21, 7, 8, 9, 10, 11, 12, 13,
                   0, 0, 8, 0x22, 14, 15, 16, 17, 18, 19, 20, 2, 4, 1};
  // FD config; send 40 bytes to node 2, step, FC CTS from node 2, step, time passes, step.
  Bytes fd = {7, 0, 0, 2, 3, 1, 40, 2, 0, 1, 3, 0x30, 0, 0, 2, 1, 255, 2};
  return {classic, fd};
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Reader in{data, size};
  static constexpr uint8_t kDl[] = {8, 12, 16, 20, 24, 32, 48, 64};
  Config cfg;
  cfg.tx_dl = kDl[in.next() % 8];
  cfg.block_size = in.next();
  cfg.st_min = in.next();
  cfg.max_wait_frames = in.next() % 4;
  cfg.n_as_us = cfg.n_bs_us = cfg.n_cr_us = 20000;
  Endpoint<2, kBuffer> ep(kSelf, cfg);
  CheckingPort port(cfg.tx_dl);
  TimeUs now = 0;
  static uint8_t payload[kBuffer + 10];
  for (size_t i = 0; i < sizeof payload; ++i) payload[i] = static_cast<uint8_t>(i);
  // The most frames one step may send: every peer's receiver one FC, every sender a whole message.
  const size_t max_per_step = 2 * (1 + frames_for(kBuffer, cfg.tx_dl));

  while (in.more()) {
    switch (in.next() % 6) {
      case 0: {  // a frame from a peer
        const NodeId src = kPeers[in.next() % 3];
        uint8_t len = static_cast<uint8_t>(in.next() % 65);
        can::Frame f{};
        f.can_id = isotp_id(kSelf, src) | CAN_EFF_FLAG;
        f.flags = len > 8 ? static_cast<uint8_t>(CANFD_FDF) : 0;
        f.len = len;
        for (uint8_t k = 0; k < len; ++k) f.data[k] = in.next();
        FUZZ_CHECK(ep.on_frame(f, now));
        break;
      }
      case 1: now += static_cast<TimeUs>(in.next()) * 97; break;
      case 2: {
        port.sent_in_step = 0;
        ep.step(now, port);
        FUZZ_CHECK(port.sent_in_step <= max_per_step);
        break;
      }
      case 3: {
        const NodeId peer = kPeers[in.next() % 3];
        const size_t len = static_cast<size_t>(in.next()) * 2;
        const Status s = ep.send(peer, payload, len, now);
        FUZZ_CHECK(s == Status::kOk || s == Status::kBusy || s == Status::kNoSpace || s == Status::kInvalidArgument);
        break;
      }
      case 4: {
        RxMessage m;
        if (ep.next_message(m)) {
          FUZZ_CHECK(m.size >= 1 && m.size <= kBuffer && m.data != nullptr);
          volatile uint8_t sink = m.data[m.size - 1];
          (void)sink;
          if (in.next() & 1) ep.release(m.peer);
        }
        break;
      }
      case 5: port.refuse = !port.refuse; break;
    }
    Event e;
    while (ep.poll_event(e)) FUZZ_CHECK(static_cast<size_t>(e.result) < kNResultCount);
  }
  // Whatever state the program left, time heals: every transfer ends, at worst after all its CFs at
  // the longest STmin (127 ms) or a timeout.
  port.refuse = false;
  for (int k = 0; k < 400 && ep.next_wakeup() != ~TimeUs{0}; ++k) {
    now += 100000;
    ep.step(now, port);
  }
  FUZZ_CHECK(!ep.tx_busy(0) && !ep.tx_busy(2) && !ep.tx_busy(5));
  FUZZ_CHECK(ep.next_wakeup() == ~TimeUs{0});
  return 0;
}
