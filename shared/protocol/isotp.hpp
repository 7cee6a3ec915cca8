// ISO 15765-2 (ISO-TP) transport: segmented messages of up to 2^32-1 bytes over CAN / CAN FD frames.
//
// Explicit state machines with static buffers and no clock inside (as Zephyr's and Linux's isotp):
//  - on_frame(frame, now) only parses and records (copies payload bytes, notes that a flow-control
//    frame is owed, stores a received flow control); it never sends.
//  - step(now, port) does the work: sends due frames to the can::Port, applies STmin and block size,
//    and runs the N_As/N_Ar, N_Bs and N_Cr timers.
// Addressing is normal fixed addressing (ids.hpp): frames from A to B carry isotp_id(B, A), both the
// data frames of A's transfer and the flow-control frames A sends for B's transfer.
//
// Supported: single, first, consecutive and flow-control frames; classic (TX_DL 8) and CAN FD
// (TX_DL 12..64) with the SF_DL escape; the 32-bit FF_DL escape (messages > 4095 bytes); block size
// and STmin both ways (including the 100..900 us codes); FC WAIT with an N_WFTmax limit; overflow
// answered at the first frame (FC OVFLW); padding; one concurrent transfer per peer and direction.
// A receiver whose buffer still holds the previous message (not yet release()d) parks the next SF/FF
// and answers an FF with FC WAIT until the buffer is free (then CTS), or OVFLW after N_WFTmax WAITs.
// Not supported: extended/mixed addressing, functional addressing (0xDB).
#pragma once

#include <cstddef>
#include <cstdint>

#include "shared/can/can_frame.hpp"
#include "shared/can/can_port.hpp"
#include "shared/core/geometry.hpp"
#include "shared/core/ring_buffer.hpp"
#include "shared/core/status.hpp"
#include "shared/protocol/ids.hpp"

namespace muitare::protocol::isotp {

// N_Result of ISO 15765-2:2016, section 8.3.7 (the names in comments).
enum class NResult : uint8_t {
  kOk = 0,       // N_OK
  kTimeoutA,     // N_TIMEOUT_A: a frame was not accepted by the bus within N_As (sender) / N_Ar (receiver)
  kTimeoutBs,    // N_TIMEOUT_Bs: the sender waited longer than N_Bs for a flow-control frame
  kTimeoutCr,    // N_TIMEOUT_Cr: the receiver waited longer than N_Cr for a consecutive frame
  kWrongSn,      // N_WRONG_SN: a consecutive frame with an unexpected sequence number
  kInvalidFs,    // N_INVALID_FS: a flow-control frame with an unknown flow status
  kUnexpPdu,     // N_UNEXP_PDU: a new SF/FF arrived during a reception (the old one is dropped)
  kWftOvrn,      // N_WFT_OVRN: more FC WAIT frames than N_WFTmax (received as sender / needed as receiver)
  kBufferOvflw,  // N_BUFFER_OVFLW: sender: the peer answered OVFLW; receiver: FF_DL did not fit
  kError,        // N_ERROR: a malformed frame inside a transfer (wrong CAN_DL), or the port failed
};
inline constexpr size_t kNResultCount = 10;
const char* to_string(NResult r);

// Flow status of a flow-control frame.
enum class FlowStatus : uint8_t { kContinueToSend = 0, kWait = 1, kOverflow = 2 };

// PCI types (high nibble of the first byte).
enum class PciType : uint8_t { kSingle = 0, kFirst = 1, kConsecutive = 2, kFlowControl = 3 };

struct Config {
  uint8_t tx_dl = 64;          // TX_DL: 8 (classic CAN) or 12, 16, 20, 24, 32, 48, 64 (CAN FD)
  bool brs = true;             // CAN FD bit-rate switch on the frames we send (ignored for TX_DL 8)
  bool pad = true;             // pad classic frames to 8 bytes (FD frames are always padded to a DLC)
  uint8_t pad_byte = 0xCC;     // ISO 15765-2 recommends 0xCC
  uint8_t block_size = 0;      // BS we announce as receiver (0 = the sender never waits again)
  uint8_t st_min = 0;          // STmin we announce, raw ISO code: 0x00..0x7F ms, 0xF1..0xF9 = 100..900 us
  uint8_t max_wait_frames = 10;  // N_WFTmax: FC WAIT frames we send (receiver) or accept (sender) in a row
  uint32_t wait_interval_us = 100000;  // receiver: one FC WAIT this often while the buffer is held
                                       // (must stay well under the peer's N_Bs)
  uint32_t n_as_us = 1000000;  // N_As (and N_Ar): time for the port to accept a frame, ISO default 1 s
  uint32_t n_bs_us = 1000000;  // N_Bs: sender's wait for a flow-control frame, ISO default 1 s
  uint32_t n_cr_us = 1000000;  // N_Cr: receiver's wait for the next consecutive frame, ISO default 1 s
};
// kOk, or kInvalidArgument for a TX_DL that is not a CAN (FD) data length >= 8.
Status validate(const Config& c);

// STmin code -> microseconds (reserved codes count as 127 ms, as the standard asks).
uint32_t st_min_us(uint8_t code);

// Largest payload a single frame carries for a TX_DL (7 for classic, TX_DL-2 for CAN FD).
constexpr size_t single_frame_capacity(uint8_t tx_dl) { return tx_dl <= 8 ? 7u : tx_dl - 2u; }
// Number of CAN frames a message of `len` bytes takes (excluding flow control).
size_t frames_for(size_t len, uint8_t tx_dl);

// ------------------------------------------------------------------------------------------------
// One direction of one transfer, capacity-free (the buffer belongs to the owner).
enum class TxState : uint8_t { kIdle, kSendSingle, kSendFirst, kWaitFlowControl, kSendConsecutive };

class Sender {
 public:
  Sender(uint8_t* buffer, size_t capacity) : buf_(buffer), cap_(capacity) {}
  void configure(const Config* cfg, uint32_t tx_id) { cfg_ = cfg; tx_id_ = tx_id; }

  // Copies the message in and starts the transfer. kBusy while one runs, kInvalidArgument for an empty
  // message, kNoSpace when it exceeds the buffer.
  Status start(const uint8_t* data, size_t len, TimeUs now);
  // Records a flow-control frame (payload of the CAN frame). Returns false (ignored) unless waiting
  // for one and it is at least 3 bytes long.
  bool on_flow_control(const uint8_t* data, size_t can_dl);
  // Sends what is due (to the port), runs N_As and N_Bs.
  void step(TimeUs now, can::Port& port);
  // The end of the last transfer (kOk or the failure), once; false when none is pending.
  bool pop_end(NResult* result);
  // Earliest time step() has something to do: <= now when it can act at once (a frame is due or a
  // flow control waits to be processed), a timeout or the STmin gate otherwise, UINT64_MAX when idle.
  TimeUs next_wakeup() const;

  TxState state() const { return state_; }
  bool busy() const { return state_ != TxState::kIdle; }
  size_t size() const { return len_; }
  void abort() { state_ = TxState::kIdle; }

 private:
  can::SendResult send_frame(const uint8_t* payload, size_t n, TimeUs now, can::Port& port) const;
  void finish(NResult r);

  uint8_t* buf_;
  size_t cap_;
  const Config* cfg_ = nullptr;
  uint32_t tx_id_ = 0;
  TxState state_ = TxState::kIdle;
  size_t len_ = 0;
  size_t offset_ = 0;       // bytes of buf_ already sent
  uint8_t next_sn_ = 1;
  uint8_t block_size_ = 0;  // from the peer's last CTS
  uint32_t st_min_us_ = 0;
  uint8_t sent_in_block_ = 0;
  uint8_t waits_ = 0;
  TimeUs due_since_ = 0;    // when the pending frame became due (N_As)
  TimeUs next_cf_at_ = 0;   // STmin gate
  TimeUs fc_deadline_ = 0;  // N_Bs
  bool fc_pending_ = false; // a flow-control frame has been recorded
  uint8_t fc_status_ = 0;
  uint8_t fc_bs_ = 0;
  uint8_t fc_stmin_ = 0;
  bool ended_ = false;      // an end not yet popped
  NResult end_ = NResult::kOk;
};

enum class RxState : uint8_t { kIdle, kSendFlowControl, kWaitConsecutive, kComplete };

class Receiver {
 public:
  Receiver(uint8_t* buffer, size_t capacity) : buf_(buffer), cap_(capacity) {}
  void configure(const Config* cfg, uint32_t tx_id) { cfg_ = cfg; tx_id_ = tx_id; }

  // Parses a SF, FF or CF (payload of the CAN frame, can_dl bytes). Returns true when the frame was
  // taken; false when it was ignored (not expected now, or malformed outside a transfer). What it ends
  // (a completed message, an aborted reception) is reported by pop_end().
  bool on_frame(const uint8_t* data, size_t can_dl, TimeUs now);
  // Sends the owed flow-control frame, runs N_Ar and N_Cr.
  void step(TimeUs now, can::Port& port);
  // Ended receptions, oldest first: kOk for a completed message (now held, see message()), or the
  // failure; *size is the announced message length.
  bool pop_end(NResult* result, size_t* size);
  TimeUs next_wakeup() const;

  RxState state() const { return state_; }
  // Consecutive frames dropped as exact repeats of the one before (same SN, same bytes): the bus
  // delivered a frame twice (CAN's double reception after a late error frame), nothing was lost.
  uint32_t duplicates() const { return duplicates_; }
  // Consecutive frames that arrived one place early (SN + 1 before SN: the bus reordered two frames),
  // held and taken after the one they overtook (session 5; ISO 15765-2 would abort with N_WRONG_SN).
  uint32_t reordered() const { return reordered_; }
  // The completed message, held until release(); nullptr when there is none.
  const uint8_t* message(size_t* len) const;
  void release();

 private:
  void fail(NResult r);
  void push_end(NResult r, size_t size);
  bool send_flow_control(FlowStatus fs, TimeUs now, can::Port& port) const;
  void take_single(const uint8_t* data, size_t sf_dl, size_t off);
  void take_first(const uint8_t* data, size_t can_dl, size_t ff_dl, size_t off, TimeUs now);
  void park(const uint8_t* data, size_t can_dl, TimeUs now);
  void unpark(TimeUs now);
  void take_consecutive(const uint8_t* data, size_t can_dl, TimeUs now);

  struct End {
    NResult result = NResult::kOk;
    size_t size = 0;
  };
  static constexpr size_t kMaxEnds = 4;  // one on_frame() can end at most two receptions

  uint8_t* buf_;
  size_t cap_;
  const Config* cfg_ = nullptr;
  uint32_t tx_id_ = 0;
  RxState state_ = RxState::kIdle;
  size_t len_ = 0;        // FF_DL / SF_DL
  size_t received_ = 0;
  size_t rx_dl_ = 8;      // RX_DL: CAN_DL of the first frame
  uint8_t next_sn_ = 1;
  size_t last_cf_bytes_ = 0;  // payload bytes the last CF added (0: none since the FF)
  size_t last_cf_dl_ = 0;
  uint32_t duplicates_ = 0;
  uint32_t reordered_ = 0;
  // One CF that came one place early, waiting for the CF it overtook.
  bool early_held_ = false;
  uint8_t early_frame_[64] = {};
  size_t early_len_ = 0;
  uint8_t in_block_ = 0;
  TimeUs due_since_ = 0;  // when the owed FC became due (N_Ar)
  TimeUs cf_deadline_ = 0;
  bool overflow_owed_ = false;  // an FC OVFLW is owed for a first frame we cannot take
  TimeUs overflow_due_since_ = 0;
  // A SF/FF that came while the buffer was held, taken once it is released.
  bool parked_ = false;
  uint8_t parked_frame_[64] = {};
  size_t parked_len_ = 0;
  TimeUs parked_since_ = 0;   // N_Ar for the WAIT frames
  TimeUs next_wait_at_ = 0;
  uint8_t waits_sent_ = 0;
  End ends_[kMaxEnds];
  size_t n_ends_ = 0;
  size_t first_end_ = 0;
};

// ------------------------------------------------------------------------------------------------
// A node's ISO-TP endpoint: one Sender and one Receiver per peer, peers bound on first contact.
enum class Direction : uint8_t { kTx, kRx };

struct Event {
  NodeId peer = 0;
  Direction direction = Direction::kTx;
  NResult result = NResult::kOk;
  uint32_t size = 0;  // message length in bytes
};

struct RxMessage {
  NodeId peer = 0;
  const uint8_t* data = nullptr;  // valid until release(peer)
  size_t size = 0;
};

struct Counters {
  uint64_t frames_in = 0;        // ISO-TP frames addressed to us
  uint64_t frames_out = 0;       // frames handed to the port
  uint64_t frames_ignored = 0;   // addressed to us but not expected / malformed outside a transfer
  uint64_t messages_sent = 0;
  uint64_t messages_received = 0;
  uint64_t no_peer_slot = 0;     // frames or sends for a peer beyond kMaxPeers
  uint64_t duplicate_frames = 0; // consecutive frames received twice in a row, dropped (Receiver::duplicates)
  uint64_t reordered_frames = 0; // consecutive frames one place early, held and taken in order (Receiver::reordered)
  uint64_t events_lost = 0;      // events dropped because the event queue was full
  uint64_t results[kNResultCount] = {};  // ended transfers by N_Result (both directions)
};

class EndpointBase {
 public:
  // kOk; kInvalidArgument (bad config); kBusy (a transfer to peer is running); kNoSpace (too big or no
  // free peer slot).
  Status send(NodeId peer, const uint8_t* data, size_t len, TimeUs now);
  // Takes a frame off the bus. Returns true when it was an ISO-TP frame addressed to this node.
  bool on_frame(const can::Frame& f, TimeUs now);
  // Sends due frames (flow control first, then data), runs every timer, queues events.
  void step(TimeUs now, can::Port& port);
  // Earliest time step() has work (for simulators that jump the clock); UINT64_MAX when none.
  TimeUs next_wakeup() const;

  // The oldest completed message not yet released (round robin over peers).
  bool next_message(RxMessage& out);
  // Frees the peer's receive buffer for its next message (until then a new FF is answered with FC WAIT).
  void release(NodeId peer);
  // Ended transfers, oldest first.
  bool poll_event(Event& out) { return events_.pop(out) == Status::kOk; }

  bool tx_busy(NodeId peer) const;
  NodeId self() const { return self_; }
  const Config& config() const { return cfg_; }
  const Counters& counters() const { return counters_; }

 protected:
  struct Slot {
    bool bound = false;
    NodeId peer = 0;
    Sender* tx = nullptr;
    Receiver* rx = nullptr;
  };
  EndpointBase(NodeId self, const Config& cfg, Slot* slots, size_t n_slots);
  EndpointBase(const EndpointBase&) = delete;
  EndpointBase& operator=(const EndpointBase&) = delete;
  ~EndpointBase() = default;

 private:
  Slot* find(NodeId peer) const;
  Slot* bind(NodeId peer);
  void push_event(const Event& e);

  NodeId self_;
  Config cfg_;
  bool cfg_ok_;
  Slot* slots_;
  size_t n_slots_;
  size_t rr_ = 0;  // round-robin start for next_message()
  RingBuffer<Event, 32> events_;
  Counters counters_;
};

// kMaxPeers concurrent peers; each has a kRxBytes receive and a kTxBytes transmit buffer.
// Firmware: IsoTpEndpoint<1, 4096> (the server only). Server: IsoTpEndpoint<kMaxAgents, 8192>.
template <size_t kMaxPeers, size_t kRxBytes, size_t kTxBytes = kRxBytes>
class Endpoint : public EndpointBase {
  static_assert(kMaxPeers > 0 && kRxBytes > 0 && kTxBytes > 0, "an endpoint needs peers and buffers");

 public:
  Endpoint(NodeId self, const Config& cfg) : EndpointBase(self, cfg, slots_, kMaxPeers) {}

 private:
  struct Storage {
    uint8_t tx_buf[kTxBytes];
    uint8_t rx_buf[kRxBytes];
    Sender tx{tx_buf, kTxBytes};
    Receiver rx{rx_buf, kRxBytes};
  };
  // EndpointBase's constructor only stores the slots pointer; the slots get their channels here, after
  // the members are constructed (members initialise in declaration order).
  struct Wiring {
    explicit Wiring(Slot* slots, Storage* storage) {
      for (size_t i = 0; i < kMaxPeers; ++i) {
        slots[i].tx = &storage[i].tx;
        slots[i].rx = &storage[i].rx;
      }
    }
  };
  Slot slots_[kMaxPeers];
  Storage storage_[kMaxPeers];
  Wiring wiring_{slots_, storage_};
};

}  // namespace muitare::protocol::isotp
