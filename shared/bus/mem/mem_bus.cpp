#include "shared/bus/mem/mem_bus.hpp"

#include <algorithm>

#include "shared/bus/frame_check.hpp"
#include "shared/core/assert.hpp"

namespace muitare::bus {
namespace {

// The order in which identifiers win arbitration (lower wins): base id, then SRR/RTR, then IDE,
// then the 18 extension bits. A base-format frame beats an extended one with the same base id.
uint64_t arbitration_key(const can::Frame& f) {
  const uint32_t id = can::raw_id(f);
  if (can::is_extended(f)) {
    const uint64_t base = id >> 18;
    const uint64_t rtr = (!can::is_fd(f) && (f.can_id & CAN_RTR_FLAG) != 0) ? 1 : 0;
    return (base << 21) | (1ull << 20) | (1ull << 19) | (uint64_t{id & 0x3FFFFu} << 1) | rtr;
  }
  const uint64_t rtr = (!can::is_fd(f) && (f.can_id & CAN_RTR_FLAG) != 0) ? 1 : 0;
  return (uint64_t{id} << 21) | (rtr << 20);
}

uint64_t overlap(uint64_t a0, uint64_t a1, uint64_t b0, uint64_t b1) {
  const uint64_t lo = std::max(a0, b0);
  const uint64_t hi = std::min(a1, b1);
  return hi > lo ? hi - lo : 0;
}

TimeUs ceil_us(uint64_t ns) { return static_cast<TimeUs>((ns + 999) / 1000); }

}  // namespace

// ---- MemPort -------------------------------------------------------------------------------------

MemPort::~MemPort() {
  if (bus_ != nullptr) bus_->detach(*this);
}

can::SendResult MemPort::send(const can::Frame& frame, TimeUs /*deadline_us*/) {
  if (bus_ == nullptr) {
    ++counters_.errors;
    return can::SendResult::kError;
  }
  return bus_->enqueue(*this, frame);
}

can::ReceiveResult MemPort::receive(can::Frame& out, TimeUs* timestamp_us) {
  if (rx_.empty()) return can::ReceiveResult::kEmpty;
  out = rx_.front().frame;
  if (timestamp_us != nullptr) *timestamp_us = rx_.front().timestamp_us;
  rx_.pop_front();
  ++counters_.rx_frames;
  return can::ReceiveResult::kFrame;
}

// ---- MemBus --------------------------------------------------------------------------------------

MemBus::MemBus(const MemBusConfig& config) : config_(config), rng_(config.faults.seed) {
  MUITARE_ASSERT(config_.rates.nominal_bps > 0 && config_.rates.data_bps > 0);
}

MemBus::~MemBus() {
  // Ports that outlive the bus are cut off: their sends fail with kError.
  for (MemPort* p : ports_) p->bus_ = nullptr;
}

std::unique_ptr<MemPort> MemBus::attach(const PortOptions& options) {
  std::unique_ptr<MemPort> port(new MemPort(this, next_node_++, options));
  ports_.push_back(port.get());
  return port;
}

void MemBus::detach(MemPort& port) {
  ports_.erase(std::remove(ports_.begin(), ports_.end(), &port), ports_.end());
  if (on_wire_valid_ && on_wire_.sender == &port) on_wire_.sender = nullptr;
  for (Delayed& d : delayed_)
    if (d.sender == &port) d.sender = nullptr;
}

uint64_t MemBus::frame_duration_ns(const can::Frame& frame) const {
  return bus::frame_duration_ns(frame, config_.rates, config_.stuffing);
}

can::SendResult MemBus::enqueue(MemPort& port, const can::Frame& frame) {
  if (!frame_is_valid(frame) || (can::is_fd(frame) && !config_.fd_enabled)) {
    ++port.counters_.errors;
    return can::SendResult::kError;
  }
  if (bus_off_interval(now_ns_) != nullptr) {
    ++port.counters_.errors;
    ++fault_counters_.bus_off_refused;
    return can::SendResult::kError;
  }
  if (port.tx_.size() >= config_.tx_queue_frames) {
    ++port.counters_.tx_overflows;
    return can::SendResult::kNoSpace;
  }
  port.tx_.push_back({frame, now_ns_});
  ++port.counters_.tx_frames;
  return can::SendResult::kSent;
}

void MemBus::schedule_bus_off(TimeUs start_us, TimeUs end_us) {
  if (end_us <= start_us) return;
  bus_off_.push_back({start_us * 1000, end_us * 1000, false});
}

bool MemBus::bus_off_at(TimeUs t_us) const { return bus_off_interval(t_us * 1000) != nullptr; }

const MemBus::Interval* MemBus::bus_off_interval(uint64_t t_ns) const {
  for (const Interval& i : bus_off_)
    if (t_ns >= i.start_ns && t_ns < i.end_ns) return &i;
  return nullptr;
}

bool MemBus::enter_due_bus_off(uint64_t t_ns) {
  bool entered = false;
  for (Interval& i : bus_off_) {
    if (i.entered || i.start_ns > t_ns) continue;
    i.entered = true;
    entered = true;
    ++fault_counters_.bus_off_periods;
    for (MemPort* p : ports_) {
      fault_counters_.bus_off_dropped += p->tx_.size();
      p->tx_.clear();
    }
    idle_ns_ = std::max(idle_ns_, i.end_ns);
  }
  return entered;
}

bool MemBus::earliest_enqueue(uint64_t* ns) const {
  bool any = false;
  for (const MemPort* p : ports_) {
    if (p->tx_.empty()) continue;
    const uint64_t t = p->tx_.front().enqueued_ns;
    if (!any || t < *ns) *ns = t;
    any = true;
  }
  return any;
}

MemPort* MemBus::pick_winner(uint64_t at_ns) const {
  MemPort* winner = nullptr;
  uint64_t best = 0;
  for (MemPort* p : ports_) {  // attach order: equal keys go to the earlier node
    if (p->tx_.empty() || p->tx_.front().enqueued_ns > at_ns) continue;
    const uint64_t key = arbitration_key(p->tx_.front().frame);
    if (winner == nullptr || key < best) {
      winner = p;
      best = key;
    }
  }
  return winner;
}

bool MemBus::start_next_transmission(uint64_t limit_ns) {
  for (;;) {
    uint64_t earliest = 0;
    if (!earliest_enqueue(&earliest)) return false;
    const uint64_t start = std::max(idle_ns_, earliest);
    if (start > limit_ns) return false;
    if (enter_due_bus_off(start)) continue;  // the queues were dropped; look again
    if (const Interval* off = bus_off_interval(start)) {
      idle_ns_ = off->end_ns;
      continue;
    }
    MemPort* winner = pick_winner(start);
    MUITARE_ASSERT(winner != nullptr);
    const MemPort::Pending head = winner->tx_.front();
    winner->tx_.pop_front();
    const FrameBits bits = frame_bits(head.frame, config_.stuffing);
    const uint64_t duration = bus::frame_duration_ns(bits, config_.rates);
    on_wire_ = OnWire{head.frame, winner, start, start + duration, bits.total()};
    on_wire_valid_ = true;
    const uint64_t delay = start - head.enqueued_ns;
    winner->stats_.queue_delay_total_ns += delay;
    winner->stats_.queue_delay_max_ns = std::max(winner->stats_.queue_delay_max_ns, delay);
    return true;
  }
}

void MemBus::complete_transmission() {
  const OnWire w = on_wire_;
  on_wire_valid_ = false;
  idle_ns_ = w.end_ns;
  deliver_delayed_until(w.end_ns);
  ++stats_.frames;
  stats_.busy_ns += w.end_ns - w.start_ns;
  recent_busy_.push_back({w.start_ns, w.end_ns, true});
  if (w.sender != nullptr) {
    ++w.sender->stats_.tx_frames;
    w.sender->stats_.tx_payload_bytes += w.frame.len;
    w.sender->stats_.tx_bits += w.bits;
  }
  const FaultConfig& f = config_.faults;
  if (!f.any()) {
    deliver(w.frame, w.sender, w.end_ns);
    return;
  }
  // Always draw all four, in this order, so one fault's setting does not shift the others' stream.
  const bool lost = rng_.chance(f.loss_probability);
  const bool duplicated = rng_.chance(f.duplicate_probability);
  const bool reordered = rng_.chance(f.reorder_probability);
  const bool bus_off = rng_.chance(f.bus_off_probability);
  const uint64_t hold_ns = (1 + rng_.next() % (f.reorder_window_us > 0 ? f.reorder_window_us : 1)) * 1000;
  if (lost) {
    ++fault_counters_.lost;
  } else if (reordered) {
    ++fault_counters_.reordered;
    delayed_.push_back({w.end_ns + hold_ns, delayed_order_++, w.frame, w.sender});
  } else {
    deliver(w.frame, w.sender, w.end_ns);
    if (duplicated) {
      ++fault_counters_.duplicated;
      deliver(w.frame, w.sender, w.end_ns);
    }
  }
  if (bus_off) bus_off_.push_back({w.end_ns, w.end_ns + f.bus_off_duration_us * 1000, false});
}

void MemBus::deliver(const can::Frame& frame, const MemPort* sender, uint64_t at_ns) {
  const TimeUs ts = ceil_us(at_ns);
  for (MemPort* p : ports_) {
    if (p == sender && !p->options_.receive_own) continue;
    if (!filters_accept(p->options_.filters, p->options_.filter_count, frame.can_id)) continue;
    if (p->rx_.size() >= config_.rx_queue_frames) {
      ++p->counters_.rx_overflows;
      continue;
    }
    p->rx_.push_back({frame, ts});
    ++stats_.deliveries;
  }
}

void MemBus::deliver_delayed_until(uint64_t t_ns) {
  while (!delayed_.empty()) {
    auto it = std::min_element(delayed_.begin(), delayed_.end(), [](const Delayed& a, const Delayed& b) {
      return a.deliver_ns != b.deliver_ns ? a.deliver_ns < b.deliver_ns : a.order < b.order;
    });
    if (it->deliver_ns > t_ns) return;
    const Delayed d = *it;
    delayed_.erase(it);
    deliver(d.frame, d.sender, d.deliver_ns);
  }
}

void MemBus::advance_to(TimeUs now_us) {
  const uint64_t t_ns = now_us * 1000;
  if (t_ns < now_ns_) return;
  for (;;) {
    if (!on_wire_valid_ && !start_next_transmission(t_ns)) break;
    if (on_wire_.end_ns > t_ns) break;
    complete_transmission();
  }
  enter_due_bus_off(t_ns);
  deliver_delayed_until(t_ns);
  now_ns_ = t_ns;
  const uint64_t window_ns = config_.load_window_us * 1000;
  while (!recent_busy_.empty() && recent_busy_.front().end_ns + window_ns <= now_ns_) recent_busy_.pop_front();
}

TimeUs MemBus::next_event_us() const {
  if (on_wire_valid_) return ceil_us(on_wire_.end_ns);
  uint64_t earliest = 0;
  uint64_t next = UINT64_MAX;
  if (earliest_enqueue(&earliest)) {
    const uint64_t start = std::max(idle_ns_, earliest);
    const MemPort* winner = pick_winner(start);
    if (winner != nullptr) next = start + frame_duration_ns(winner->tx_.front().frame);
  }
  for (const Delayed& d : delayed_) next = std::min(next, d.deliver_ns);
  return next == UINT64_MAX ? UINT64_MAX : ceil_us(next);
}

uint64_t MemBus::busy_in(uint64_t from_ns, uint64_t to_ns) const {
  uint64_t busy = 0;
  for (const Interval& i : recent_busy_) busy += overlap(i.start_ns, i.end_ns, from_ns, to_ns);
  if (on_wire_valid_) busy += overlap(on_wire_.start_ns, on_wire_.end_ns, from_ns, to_ns);
  return busy;
}

double MemBus::load_percent_window() const {
  const uint64_t window_ns = config_.load_window_us * 1000;
  const uint64_t from = now_ns_ > window_ns ? now_ns_ - window_ns : 0;
  if (now_ns_ == from) return 0.0;
  return 100.0 * static_cast<double>(busy_in(from, now_ns_)) / static_cast<double>(now_ns_ - from);
}

double MemBus::load_percent_total() const {
  if (now_ns_ == 0) return 0.0;
  uint64_t busy = stats_.busy_ns;
  if (on_wire_valid_) busy += overlap(on_wire_.start_ns, on_wire_.end_ns, 0, now_ns_);
  return 100.0 * static_cast<double>(busy) / static_cast<double>(now_ns_);
}

}  // namespace muitare::bus
