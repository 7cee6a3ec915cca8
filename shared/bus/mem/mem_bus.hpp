// The in-process CAN bus for simulation: N ports on one bus in lock-step simulated time.
// Same delivery semantics as vcan (every frame to every other attached port, own frames when asked),
// plus a timing model: nominal and data bit rates, frame durations from frame_timing.hpp,
// arbitration by identifier among the frames waiting when the bus goes idle (each port a FIFO, so
// its oldest frame competes, as with a SocketCAN queue), queueing delay, delivery when the frame's
// last bit has been sent, bus load over a window and overall, per-port tx counters; and a seeded
// fault model. Nothing happens between calls: advance_to(now) runs the bus up to `now`.
// Single-threaded by design (the simulator steps it); ports are owned by their users (a port that
// outlives its bus fails every send).
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include "shared/bus/mem/fault_model.hpp"
#include "shared/bus/mem/frame_timing.hpp"
#include "shared/bus/port_options.hpp"
#include "shared/can/can_port.hpp"

namespace muitare::bus {

struct MemBusConfig {
  BitRates rates;                             // CAN FD 1 / 5 Mbit/s by default
  bool fd_enabled = true;                     // false: a classic CAN bus, FD frames are refused (kError)
  StuffingModel stuffing = StuffingModel::kExact;
  TimeUs load_window_us = 100000;             // window of load_percent_window()
  size_t tx_queue_frames = 64;                // per port; a full queue makes send() return kNoSpace
  size_t rx_queue_frames = 4096;              // per port; overflow drops the new frame (rx_overflows)
  FaultConfig faults;
};

struct MemPortStats {
  uint64_t tx_frames = 0;         // frames whose transmission completed
  uint64_t tx_payload_bytes = 0;  // data bytes of those frames (KB/s per node = this / seconds / 1000)
  uint64_t tx_bits = 0;           // bits on the wire, stuff bits and intermission included
  uint64_t queue_delay_total_ns = 0;  // enqueue to start of transmission, summed
  uint64_t queue_delay_max_ns = 0;
};

struct MemBusStats {
  uint64_t frames = 0;      // transmissions completed
  uint64_t busy_ns = 0;     // time the bus carried bits (completed frames)
  uint64_t deliveries = 0;  // frames put in receive queues
};

class MemBus;

class MemPort final : public can::Port {
 public:
  ~MemPort() override;  // detaches; frames still queued are dropped
  MemPort(const MemPort&) = delete;
  MemPort& operator=(const MemPort&) = delete;

  // Queues the frame at the bus's current time. There is no waiting in simulated time: the deadline
  // is not used, a full queue is kNoSpace at once. kError: invalid frame, FD on a classic bus, bus-off.
  can::SendResult send(const can::Frame& frame, TimeUs deadline_us) override;
  // The timestamp is when the frame's transmission completed (rounded up to a microsecond).
  can::ReceiveResult receive(can::Frame& out, TimeUs* timestamp_us) override;
  const can::PortCounters& counters() const override { return counters_; }

  const MemPortStats& stats() const { return stats_; }
  size_t tx_pending() const { return tx_.size(); }
  size_t rx_pending() const { return rx_.size(); }
  uint32_t node() const { return node_; }  // 0, 1, ... in attach order

 private:
  friend class MemBus;
  struct Pending {
    can::Frame frame;
    uint64_t enqueued_ns;
  };
  struct Received {
    can::Frame frame;
    TimeUs timestamp_us;
  };
  MemPort(MemBus* bus, uint32_t node, const PortOptions& options) : bus_(bus), node_(node), options_(options) {}

  MemBus* bus_;
  uint32_t node_;
  PortOptions options_;
  std::deque<Pending> tx_;
  std::deque<Received> rx_;
  can::PortCounters counters_{};
  MemPortStats stats_{};
};

class MemBus {
 public:
  explicit MemBus(const MemBusConfig& config = MemBusConfig{});
  ~MemBus();
  MemBus(const MemBus&) = delete;
  MemBus& operator=(const MemBus&) = delete;

  std::unique_ptr<MemPort> attach(const PortOptions& options = PortOptions{});

  // Runs the bus up to `now_us` (later than or equal to the last call; an earlier time is ignored).
  void advance_to(TimeUs now_us);
  TimeUs now_us() const { return static_cast<TimeUs>(now_ns_ / 1000); }
  // When the frame on the wire completes, or the earliest time a queued frame could complete;
  // UINT64_MAX when nothing is queued or on the wire. Lets a simulator step to the next event.
  TimeUs next_event_us() const;

  // Bus-off from start to end (simulated time): queued frames are dropped when it begins, sends
  // during it fail with kError, nothing is transmitted.
  void schedule_bus_off(TimeUs start_us, TimeUs end_us);
  bool bus_off_at(TimeUs t_us) const;

  double load_percent_window() const;  // over the last load_window_us (or since 0 when shorter)
  double load_percent_total() const;   // since time 0
  const MemBusStats& stats() const { return stats_; }
  const FaultCounters& faults() const { return fault_counters_; }
  const MemBusConfig& config() const { return config_; }
  uint64_t frame_duration_ns(const can::Frame& frame) const;

 private:
  friend class MemPort;
  struct OnWire {
    can::Frame frame;
    MemPort* sender;  // null when the sender detached mid-frame
    uint64_t start_ns;
    uint64_t end_ns;
    uint64_t bits;
  };
  struct Delayed {
    uint64_t deliver_ns;
    uint64_t order;
    can::Frame frame;
    MemPort* sender;
  };
  struct Interval {
    uint64_t start_ns;
    uint64_t end_ns;
    bool entered;  // its start has passed: the queues were dropped
  };

  can::SendResult enqueue(MemPort& port, const can::Frame& frame);
  void detach(MemPort& port);
  bool start_next_transmission(uint64_t limit_ns);
  MemPort* pick_winner(uint64_t at_ns) const;
  bool earliest_enqueue(uint64_t* ns) const;
  bool enter_due_bus_off(uint64_t t_ns);
  void complete_transmission();
  void deliver(const can::Frame& frame, const MemPort* sender, uint64_t at_ns);
  void deliver_delayed_until(uint64_t t_ns);
  const Interval* bus_off_interval(uint64_t t_ns) const;
  uint64_t busy_in(uint64_t from_ns, uint64_t to_ns) const;

  MemBusConfig config_;
  SplitMix64 rng_;
  std::vector<MemPort*> ports_;
  uint32_t next_node_ = 0;
  uint64_t now_ns_ = 0;
  uint64_t idle_ns_ = 0;  // the bus is free from here on
  bool on_wire_valid_ = false;
  OnWire on_wire_{};
  std::vector<Delayed> delayed_;  // reordered frames, delivered at deliver_ns
  uint64_t delayed_order_ = 0;
  std::vector<Interval> bus_off_;  // scheduled and random periods (few; scanned linearly)
  std::deque<Interval> recent_busy_;  // completed transmissions within the load window
  MemBusStats stats_{};
  FaultCounters fault_counters_{};
};

}  // namespace muitare::bus
