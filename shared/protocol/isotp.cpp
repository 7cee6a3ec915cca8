// ISO 15765-2 sender, receiver and endpoint. Section numbers refer to ISO 15765-2:2016.
#include "shared/protocol/isotp.hpp"

#include <cstring>

#include "shared/protocol/messages.hpp"

namespace muitare::protocol::isotp {
namespace {

constexpr TimeUs kNever = ~static_cast<TimeUs>(0);
constexpr size_t kMaxCanDl = 64;
constexpr uint32_t kMaxShortFfDl = 4095;  // beyond this the 32-bit FF_DL escape is used (9.6.3.1)

// A frame of our ISO-TP traffic: `n` payload bytes, padded as the config asks (9.4.2).
can::Frame make_isotp_frame(const Config& cfg, uint32_t id, const uint8_t* payload, size_t n) {
  uint8_t data[kMaxCanDl];
  std::memcpy(data, payload, n);
  const bool fd = cfg.tx_dl > 8;
  // FD frames always come in valid DLC sizes; padding (as Linux CAN_ISOTP_TX_PADDING) fills short
  // frames up to 8 bytes, classic or FD.
  size_t len = fd ? can::fd_round_up(n) : n;
  if (cfg.pad && len < 8) len = 8;
  if (len > n) std::memset(data + n, cfg.pad_byte, len - n);
  can::Frame f = can::make_frame(id, data, static_cast<uint8_t>(len), fd);
  if (fd && !cfg.brs) f.flags = CANFD_FDF;
  return f;
}

bool elapsed(TimeUs now, TimeUs since, uint32_t limit_us) { return now > since && now - since > limit_us; }

}  // namespace

const char* to_string(NResult r) {
  switch (r) {
    case NResult::kOk: return "N_OK";
    case NResult::kTimeoutA: return "N_TIMEOUT_A";
    case NResult::kTimeoutBs: return "N_TIMEOUT_Bs";
    case NResult::kTimeoutCr: return "N_TIMEOUT_Cr";
    case NResult::kWrongSn: return "N_WRONG_SN";
    case NResult::kInvalidFs: return "N_INVALID_FS";
    case NResult::kUnexpPdu: return "N_UNEXP_PDU";
    case NResult::kWftOvrn: return "N_WFT_OVRN";
    case NResult::kBufferOvflw: return "N_BUFFER_OVFLW";
    case NResult::kError: return "N_ERROR";
  }
  return "N_?";
}

Status validate(const Config& c) {
  if (c.tx_dl < 8 || !can::valid_fd_len(c.tx_dl)) return Status::kInvalidArgument;
  return Status::kOk;
}

uint32_t st_min_us(uint8_t code) {
  if (code <= 0x7F) return static_cast<uint32_t>(code) * 1000u;
  if (code >= 0xF1 && code <= 0xF9) return static_cast<uint32_t>(code - 0xF0) * 100u;
  return 127000u;  // reserved values: use the longest STmin (9.6.5.5)
}

size_t frames_for(size_t len, uint8_t tx_dl) {
  if (len <= single_frame_capacity(tx_dl)) return 1;
  const size_t first = len <= kMaxShortFfDl ? tx_dl - 2u : tx_dl - 6u;
  const size_t per_cf = tx_dl - 1u;
  return 1 + (len - first + per_cf - 1) / per_cf;
}

// ------------------------------------------------------------------------------------------------
// Sender

Status Sender::start(const uint8_t* data, size_t len, TimeUs now) {
  if (cfg_ == nullptr || data == nullptr || len == 0) return Status::kInvalidArgument;
  if (busy()) return Status::kBusy;
  if (len > cap_ || len > 0xFFFFFFFFu) return Status::kNoSpace;
  std::memcpy(buf_, data, len);
  len_ = len;
  offset_ = 0;
  next_sn_ = 1;
  waits_ = 0;
  fc_pending_ = false;
  ended_ = false;
  due_since_ = now;
  state_ = len <= single_frame_capacity(cfg_->tx_dl) ? TxState::kSendSingle : TxState::kSendFirst;
  return Status::kOk;
}

bool Sender::on_flow_control(const uint8_t* data, size_t can_dl) {
  // A flow control is only expected after FF or a completed block (9.8.3); others are ignored. Several
  // may arrive before the next step() (a WAIT, then the CTS that ends it): the latest one stands.
  if (state_ != TxState::kWaitFlowControl || can_dl < 3) return false;
  fc_status_ = data[0] & 0x0F;
  fc_bs_ = data[1];
  fc_stmin_ = data[2];
  fc_pending_ = true;
  return true;
}

can::SendResult Sender::send_frame(const uint8_t* payload, size_t n, TimeUs now, can::Port& port) const {
  return port.send(make_isotp_frame(*cfg_, tx_id_, payload, n), now);
}

void Sender::finish(NResult r) {
  state_ = TxState::kIdle;
  ended_ = true;
  end_ = r;
}

bool Sender::pop_end(NResult* result) {
  if (!ended_) return false;
  ended_ = false;
  *result = end_;
  return true;
}

void Sender::step(TimeUs now, can::Port& port) {
  if (cfg_ == nullptr) return;
  const size_t dl = cfg_->tx_dl;
  uint8_t p[kMaxCanDl];
  for (;;) {
    switch (state_) {
      case TxState::kIdle: return;

      case TxState::kSendSingle:
      case TxState::kSendFirst: {
        size_t n = 0, data_bytes = 0;
        if (state_ == TxState::kSendSingle) {
          if (dl <= 8 || len_ <= 7) {  // classic SF (9.6.2.1)
            p[0] = static_cast<uint8_t>(len_);
            n = 1;
          } else {  // SF_DL escape for CAN_DL > 8
            p[0] = 0;
            p[1] = static_cast<uint8_t>(len_);
            n = 2;
          }
          data_bytes = len_;
        } else if (len_ <= kMaxShortFfDl) {  // FF with 12-bit FF_DL (9.6.3)
          p[0] = static_cast<uint8_t>(0x10 | (len_ >> 8));
          p[1] = static_cast<uint8_t>(len_ & 0xFF);
          n = 2;
          data_bytes = dl - 2;
        } else {  // FF_DL escape: 32 bits, big-endian
          p[0] = 0x10;
          p[1] = 0;
          p[2] = static_cast<uint8_t>(len_ >> 24);
          p[3] = static_cast<uint8_t>(len_ >> 16);
          p[4] = static_cast<uint8_t>(len_ >> 8);
          p[5] = static_cast<uint8_t>(len_);
          n = 6;
          data_bytes = dl - 6;
        }
        std::memcpy(p + n, buf_, data_bytes);
        const can::SendResult sr = send_frame(p, n + data_bytes, now, port);
        if (sr == can::SendResult::kError) return finish(NResult::kError);
        if (sr == can::SendResult::kNoSpace) {
          if (elapsed(now, due_since_, cfg_->n_as_us)) finish(NResult::kTimeoutA);
          return;
        }
        if (state_ == TxState::kSendSingle) return finish(NResult::kOk);
        offset_ = data_bytes;
        state_ = TxState::kWaitFlowControl;
        fc_deadline_ = now + cfg_->n_bs_us;
        break;
      }

      case TxState::kWaitFlowControl: {
        if (!fc_pending_) {
          if (now > fc_deadline_) finish(NResult::kTimeoutBs);
          return;
        }
        fc_pending_ = false;
        switch (fc_status_) {
          case static_cast<uint8_t>(FlowStatus::kContinueToSend):
            block_size_ = fc_bs_;
            st_min_us_ = st_min_us(fc_stmin_);
            sent_in_block_ = 0;
            waits_ = 0;
            state_ = TxState::kSendConsecutive;
            next_cf_at_ = now;  // STmin separates CFs; the first one may go at once
            due_since_ = now;
            break;
          case static_cast<uint8_t>(FlowStatus::kWait):
            if (++waits_ > cfg_->max_wait_frames) return finish(NResult::kWftOvrn);
            fc_deadline_ = now + cfg_->n_bs_us;  // N_Bs restarts with every WAIT (9.8.3)
            return;
          case static_cast<uint8_t>(FlowStatus::kOverflow):
            return finish(NResult::kBufferOvflw);
          default:
            return finish(NResult::kInvalidFs);
        }
        break;
      }

      case TxState::kSendConsecutive: {
        if (now < next_cf_at_) return;
        const size_t room = dl - 1;
        const size_t data_bytes = len_ - offset_ < room ? len_ - offset_ : room;
        p[0] = static_cast<uint8_t>(0x20 | next_sn_);
        std::memcpy(p + 1, buf_ + offset_, data_bytes);
        const can::SendResult sr = send_frame(p, 1 + data_bytes, now, port);
        if (sr == can::SendResult::kError) return finish(NResult::kError);
        if (sr == can::SendResult::kNoSpace) {
          if (elapsed(now, due_since_, cfg_->n_as_us)) finish(NResult::kTimeoutA);
          return;
        }
        offset_ += data_bytes;
        next_sn_ = static_cast<uint8_t>((next_sn_ + 1) & 0x0F);
        if (offset_ == len_) return finish(NResult::kOk);
        if (block_size_ != 0 && ++sent_in_block_ == block_size_) {
          state_ = TxState::kWaitFlowControl;
          fc_deadline_ = now + cfg_->n_bs_us;
          return;
        }
        next_cf_at_ = now + st_min_us_;
        due_since_ = next_cf_at_;
        break;
      }
    }
  }
}

TimeUs Sender::next_wakeup() const {
  switch (state_) {
    case TxState::kIdle: return kNever;
    case TxState::kSendSingle:
    case TxState::kSendFirst: return due_since_;
    case TxState::kWaitFlowControl: return fc_pending_ ? 0 : fc_deadline_ + 1;
    case TxState::kSendConsecutive: return next_cf_at_;
  }
  return kNever;
}

// ------------------------------------------------------------------------------------------------
// Receiver

void Receiver::push_end(NResult r, size_t size) {
  if (n_ends_ == kMaxEnds) {  // cannot happen with pop_end() after every step; keep the newest
    first_end_ = (first_end_ + 1) % kMaxEnds;
    --n_ends_;
  }
  ends_[(first_end_ + n_ends_) % kMaxEnds] = End{r, size};
  ++n_ends_;
}

bool Receiver::pop_end(NResult* result, size_t* size) {
  if (n_ends_ == 0) return false;
  *result = ends_[first_end_].result;
  *size = ends_[first_end_].size;
  first_end_ = (first_end_ + 1) % kMaxEnds;
  --n_ends_;
  return true;
}

void Receiver::fail(NResult r) {
  push_end(r, len_);
  state_ = RxState::kIdle;
  early_held_ = false;
}

namespace {

// SF_DL and the data offset of a single frame; false when it is malformed (9.6.2).
bool parse_single(const uint8_t* data, size_t can_dl, size_t* sf_dl, size_t* off) {
  if (can_dl <= 8) {
    *sf_dl = data[0] & 0x0F;
    *off = 1;
  } else {
    if ((data[0] & 0x0F) != 0) return false;
    *sf_dl = data[1];
    *off = 2;
    if (*sf_dl <= 7) return false;  // the escape is only for what a classic SF cannot carry
  }
  return *sf_dl != 0 && *sf_dl <= can_dl - *off;
}

// FF_DL and the data offset of a first frame; false when it is malformed (9.6.3).
bool parse_first(const uint8_t* data, size_t can_dl, size_t* ff_dl, size_t* off) {
  if (can_dl < 8) return false;  // an FF always fills its frame: CAN_DL = RX_DL >= 8
  *ff_dl = static_cast<size_t>(data[0] & 0x0F) << 8 | data[1];
  *off = 2;
  if (*ff_dl == 0) {
    *ff_dl = static_cast<size_t>(data[2]) << 24 | static_cast<size_t>(data[3]) << 16 |
             static_cast<size_t>(data[4]) << 8 | data[5];
    *off = 6;
    if (*ff_dl <= kMaxShortFfDl) return false;  // the escape is only for FF_DL > 4095
  }
  const size_t ff_dl_min = can_dl == 8 ? 8 : can_dl - 1;  // below that it would have been an SF
  return *ff_dl >= ff_dl_min;
}

}  // namespace

void Receiver::take_single(const uint8_t* data, size_t sf_dl, size_t off) {
  std::memcpy(buf_, data + off, sf_dl);
  len_ = sf_dl;
  received_ = sf_dl;
  state_ = RxState::kComplete;
  push_end(NResult::kOk, sf_dl);
}

void Receiver::take_first(const uint8_t* data, size_t can_dl, size_t ff_dl, size_t off, TimeUs now) {
  overflow_owed_ = false;  // this FF supersedes an OVFLW owed for an earlier one
  len_ = ff_dl;
  received_ = can_dl - off;
  std::memcpy(buf_, data + off, received_);
  rx_dl_ = can_dl;
  next_sn_ = 1;
  last_cf_bytes_ = 0;
  early_held_ = false;
  in_block_ = 0;
  state_ = RxState::kSendFlowControl;
  due_since_ = now;
}

void Receiver::park(const uint8_t* data, size_t can_dl, TimeUs now) {
  if (parked_) push_end(NResult::kUnexpPdu, 0);  // the peer started over; the older one is gone
  std::memcpy(parked_frame_, data, can_dl);
  parked_len_ = can_dl;
  parked_ = true;
  parked_since_ = now;
  next_wait_at_ = now;
  waits_sent_ = 0;
}

void Receiver::unpark(TimeUs now) {
  parked_ = false;
  size_t dl = 0, off = 0;
  if ((parked_frame_[0] >> 4) == static_cast<uint8_t>(PciType::kSingle)) {
    if (parse_single(parked_frame_, parked_len_, &dl, &off)) take_single(parked_frame_, dl, off);
  } else if (parse_first(parked_frame_, parked_len_, &dl, &off)) {
    take_first(parked_frame_, parked_len_, dl, off, now);
  }
}

bool Receiver::on_frame(const uint8_t* data, size_t can_dl, TimeUs now) {
  if (cfg_ == nullptr || can_dl == 0 || can_dl > kMaxCanDl) return false;
  if (can_dl > 8 && !can::valid_fd_len(can_dl)) return false;
  const bool in_progress = state_ == RxState::kSendFlowControl || state_ == RxState::kWaitConsecutive;
  size_t dl = 0, off = 0;
  switch (static_cast<PciType>(data[0] >> 4)) {
    case PciType::kSingle: {
      if (!parse_single(data, can_dl, &dl, &off) || dl > cap_) return false;
      if (state_ == RxState::kComplete) {
        park(data, can_dl, now);  // taken when the held message is released
        return true;
      }
      if (in_progress) fail(NResult::kUnexpPdu);  // a new SF ends the running reception (9.8.2)
      take_single(data, dl, off);
      return true;
    }

    case PciType::kFirst: {
      if (!parse_first(data, can_dl, &dl, &off)) return false;
      if (in_progress) fail(NResult::kUnexpPdu);
      if (dl > cap_) {
        // Overflow is answered at the first frame (9.6.5.2).
        overflow_owed_ = true;
        overflow_due_since_ = now;
        push_end(NResult::kBufferOvflw, dl);
        if (state_ != RxState::kComplete) state_ = RxState::kIdle;
        return true;
      }
      if (state_ == RxState::kComplete) {
        park(data, can_dl, now);  // answered with FC WAIT until the held message is released
        return true;
      }
      take_first(data, can_dl, dl, off, now);
      return true;
    }

    case PciType::kConsecutive: {
      if (state_ != RxState::kWaitConsecutive) return false;  // unexpected CF: ignored (9.8.2)
      // The previous CF again, byte for byte: a duplicate from the bus, not a lost frame. A sender
      // that restarts a transfer begins with a new FF, so an identical repeat is never new data.
      // (ISO 15765-2 would abort with N_WRONG_SN; a receiver that drops it loses nothing.)
      if (last_cf_bytes_ != 0 && (data[0] & 0x0F) == ((next_sn_ + 15) & 0x0F) && can_dl == last_cf_dl_ &&
          std::memcmp(data + 1, buf_ + received_ - last_cf_bytes_, last_cf_bytes_) == 0) {
        ++duplicates_;
        return true;
      }
      const uint8_t sn = data[0] & 0x0F;
      if (sn != next_sn_) {
        // One frame early (the bus swapped it with the one before): hold it for the one it overtook,
        // unless one is held already (then two are out of place: abort as the standard says). Its
        // exact repeat is a bus duplicate of the held frame.
        const bool early = sn == ((next_sn_ + 1) & 0x0F);
        if (early && early_held_ && can_dl == early_len_ && std::memcmp(data, early_frame_, can_dl) == 0) {
          ++duplicates_;
          return true;
        }
        if (early && !early_held_ && (cfg_->block_size == 0 || in_block_ + 1u < cfg_->block_size)) {
          std::memcpy(early_frame_, data, can_dl);
          early_len_ = can_dl;
          early_held_ = true;
          return true;
        }
        fail(NResult::kWrongSn);
        return true;
      }
      take_consecutive(data, can_dl, now);
      if (early_held_ && state_ == RxState::kWaitConsecutive) {
        early_held_ = false;
        ++reordered_;
        take_consecutive(early_frame_, early_len_, now);
      } else {
        early_held_ = false;  // the message (or its block) ended before the held frame: not data of ours
      }
      return true;
    }

    default: return false;  // FC frames belong to the sender; PCI 4..15 are reserved
  }
}

// Takes the consecutive frame with the expected SN: its length rules, the data, the block and the end.
void Receiver::take_consecutive(const uint8_t* data, size_t can_dl, TimeUs now) {
  const size_t remaining = len_ - received_;
  size_t n = 0;
  if (remaining > rx_dl_ - 1) {
    if (can_dl != rx_dl_) {  // only the last CF may be shorter than RX_DL
      fail(NResult::kError);
      return;
    }
    n = rx_dl_ - 1;
  } else {
    if (can_dl < remaining + 1 || can_dl > rx_dl_) {
      fail(NResult::kError);
      return;
    }
    n = remaining;
  }
  std::memcpy(buf_ + received_, data + 1, n);
  received_ += n;
  last_cf_bytes_ = n;
  last_cf_dl_ = can_dl;
  next_sn_ = static_cast<uint8_t>((next_sn_ + 1) & 0x0F);
  if (received_ == len_) {
    state_ = RxState::kComplete;
    push_end(NResult::kOk, len_);
  } else if (cfg_->block_size != 0 && ++in_block_ == cfg_->block_size) {
    in_block_ = 0;
    state_ = RxState::kSendFlowControl;
    due_since_ = now;
  } else {
    cf_deadline_ = now + cfg_->n_cr_us;
  }
}

bool Receiver::send_flow_control(FlowStatus fs, TimeUs now, can::Port& port) const {
  uint8_t p[3];
  p[0] = static_cast<uint8_t>(0x30 | static_cast<uint8_t>(fs));
  p[1] = fs == FlowStatus::kContinueToSend ? cfg_->block_size : 0;
  p[2] = fs == FlowStatus::kContinueToSend ? cfg_->st_min : 0;
  return port.send(make_isotp_frame(*cfg_, tx_id_, p, 3), now) == can::SendResult::kSent;
}

void Receiver::step(TimeUs now, can::Port& port) {
  if (cfg_ == nullptr) return;
  if (parked_) {
    const bool parked_ff = (parked_frame_[0] >> 4) == static_cast<uint8_t>(PciType::kFirst);
    if (state_ != RxState::kComplete) {
      unpark(now);  // the buffer is free: take it now (an FF then gets its CTS below)
    } else if (parked_ff && now >= next_wait_at_) {
      if (waits_sent_ >= cfg_->max_wait_frames) {
        // Cannot send CTS after N_WFTmax WAITs (9.7.5): give up and tell the peer at once.
        parked_ = false;
        overflow_owed_ = true;
        overflow_due_since_ = now;
        push_end(NResult::kWftOvrn, 0);
      } else if (send_flow_control(FlowStatus::kWait, now, port)) {
        ++waits_sent_;
        parked_since_ = now;
        next_wait_at_ = now + cfg_->wait_interval_us;
      } else if (elapsed(now, parked_since_, cfg_->n_as_us)) {
        parked_ = false;
        push_end(NResult::kTimeoutA, 0);  // N_Ar for the WAIT
      }
    }
  }
  if (overflow_owed_) {
    if (send_flow_control(FlowStatus::kOverflow, now, port) || elapsed(now, overflow_due_since_, cfg_->n_as_us))
      overflow_owed_ = false;  // the reception was already reported
  }
  if (state_ == RxState::kSendFlowControl) {
    if (send_flow_control(FlowStatus::kContinueToSend, now, port)) {
      state_ = RxState::kWaitConsecutive;
      cf_deadline_ = now + cfg_->n_cr_us;
    } else if (elapsed(now, due_since_, cfg_->n_as_us)) {
      fail(NResult::kTimeoutA);  // N_Ar
    }
  } else if (state_ == RxState::kWaitConsecutive && now > cf_deadline_) {
    fail(NResult::kTimeoutCr);
  }
}

TimeUs Receiver::next_wakeup() const {
  TimeUs t = kNever;
  if (parked_) {
    if (state_ != RxState::kComplete) t = 0;
    else if ((parked_frame_[0] >> 4) == static_cast<uint8_t>(PciType::kFirst)) t = next_wait_at_;
  }
  if (overflow_owed_ && overflow_due_since_ < t) t = overflow_due_since_;
  if (state_ == RxState::kSendFlowControl && due_since_ < t) t = due_since_;
  if (state_ == RxState::kWaitConsecutive && cf_deadline_ + 1 < t) t = cf_deadline_ + 1;
  return t;
}

const uint8_t* Receiver::message(size_t* len) const {
  if (state_ != RxState::kComplete) return nullptr;
  *len = len_;
  return buf_;
}

void Receiver::release() {
  if (state_ == RxState::kComplete) state_ = RxState::kIdle;
}

// ------------------------------------------------------------------------------------------------
// Endpoint

namespace {

// Counts what the channels hand to the real port.
class CountingPort final : public can::Port {
 public:
  CountingPort(can::Port& inner, uint64_t& sent) : inner_(inner), sent_(sent) {}
  can::SendResult send(const can::Frame& f, TimeUs deadline) override {
    const can::SendResult r = inner_.send(f, deadline);
    if (r == can::SendResult::kSent) ++sent_;
    return r;
  }
  can::ReceiveResult receive(can::Frame& out, TimeUs* ts) override { return inner_.receive(out, ts); }
  const can::PortCounters& counters() const override { return inner_.counters(); }

 private:
  can::Port& inner_;
  uint64_t& sent_;
};

}  // namespace

EndpointBase::EndpointBase(NodeId self, const Config& cfg, Slot* slots, size_t n_slots)
    : self_(self), cfg_(cfg), cfg_ok_(validate(cfg) == Status::kOk), slots_(slots), n_slots_(n_slots) {}

EndpointBase::Slot* EndpointBase::find(NodeId peer) const {
  for (size_t i = 0; i < n_slots_; ++i)
    if (slots_[i].bound && slots_[i].peer == peer) return &slots_[i];
  return nullptr;
}

EndpointBase::Slot* EndpointBase::bind(NodeId peer) {
  if (Slot* s = find(peer)) return s;
  for (size_t i = 0; i < n_slots_; ++i) {
    Slot& s = slots_[i];
    if (s.bound) continue;
    s.bound = true;
    s.peer = peer;
    s.tx->configure(&cfg_, isotp_id(peer, self_));
    s.rx->configure(&cfg_, isotp_id(peer, self_));  // our FC frames go out on the same identifier
    return &s;
  }
  ++counters_.no_peer_slot;
  return nullptr;
}

void EndpointBase::push_event(const Event& e) {
  ++counters_.results[static_cast<size_t>(e.result)];
  if (events_.push(e) != Status::kOk) ++counters_.events_lost;
}

Status EndpointBase::send(NodeId peer, const uint8_t* data, size_t len, TimeUs now) {
  if (!cfg_ok_ || peer == self_ || peer == kBroadcast) return Status::kInvalidArgument;
  Slot* s = bind(peer);
  if (s == nullptr) return Status::kNoSpace;
  return s->tx->start(data, len, now);
}

bool EndpointBase::on_frame(const can::Frame& f, TimeUs now) {
  CanId id;
  if (decode_id(f, id) != Status::kOk || id.type != MsgType::kIsoTpPhysical || id.version != kIsoTpIdVersion)
    return false;
  if (id.dst != self_ || id.src == self_ || !cfg_ok_) return false;
  ++counters_.frames_in;
  if (f.len == 0 || (!can::is_fd(f) && f.len > 8)) {
    ++counters_.frames_ignored;
    return true;
  }
  const auto pci = static_cast<PciType>(f.data[0] >> 4);
  // Only a frame that starts a transfer may bind a new peer.
  Slot* s = (pci == PciType::kSingle || pci == PciType::kFirst) ? bind(id.src) : find(id.src);
  if (s == nullptr) {
    ++counters_.frames_ignored;
    return true;
  }
  const uint32_t dups = s->rx->duplicates(), early = s->rx->reordered();
  const bool taken = pci == PciType::kFlowControl ? s->tx->on_flow_control(f.data, f.len)
                                                   : s->rx->on_frame(f.data, f.len, now);
  if (!taken) ++counters_.frames_ignored;
  counters_.duplicate_frames += s->rx->duplicates() - dups;
  counters_.reordered_frames += s->rx->reordered() - early;
  return true;
}

void EndpointBase::step(TimeUs now, can::Port& port) {
  CountingPort counting(port, counters_.frames_out);
  // Flow control first: it unblocks a peer, our own data can wait a moment.
  for (size_t i = 0; i < n_slots_; ++i)
    if (slots_[i].bound) slots_[i].rx->step(now, counting);
  for (size_t i = 0; i < n_slots_; ++i)
    if (slots_[i].bound) slots_[i].tx->step(now, counting);
  for (size_t i = 0; i < n_slots_; ++i) {
    Slot& s = slots_[i];
    if (!s.bound) continue;
    NResult r;
    size_t size = 0;
    while (s.rx->pop_end(&r, &size)) {
      if (r == NResult::kOk) ++counters_.messages_received;
      push_event(Event{s.peer, Direction::kRx, r, static_cast<uint32_t>(size)});
    }
    if (s.tx->pop_end(&r)) {
      if (r == NResult::kOk) ++counters_.messages_sent;
      push_event(Event{s.peer, Direction::kTx, r, static_cast<uint32_t>(s.tx->size())});
    }
  }
}

TimeUs EndpointBase::next_wakeup() const {
  TimeUs t = kNever;
  for (size_t i = 0; i < n_slots_; ++i) {
    if (!slots_[i].bound) continue;
    const TimeUs a = slots_[i].tx->next_wakeup(), b = slots_[i].rx->next_wakeup();
    if (a < t) t = a;
    if (b < t) t = b;
  }
  return t;
}

bool EndpointBase::next_message(RxMessage& out) {
  for (size_t k = 0; k < n_slots_; ++k) {
    const size_t i = (rr_ + k) % n_slots_;
    Slot& s = slots_[i];
    if (!s.bound) continue;
    size_t len = 0;
    const uint8_t* data = s.rx->message(&len);
    if (data == nullptr) continue;
    out = RxMessage{s.peer, data, len};
    rr_ = (i + 1) % n_slots_;
    return true;
  }
  return false;
}

void EndpointBase::release(NodeId peer) {
  if (Slot* s = find(peer)) s->rx->release();
}

bool EndpointBase::tx_busy(NodeId peer) const {
  const Slot* s = find(peer);
  return s != nullptr && s->tx->busy();
}

}  // namespace muitare::protocol::isotp
