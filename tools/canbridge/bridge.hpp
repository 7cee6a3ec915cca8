// The bridge: one bus port, one network link, two bounded queues, one poll() loop. Frames read from
// the bus go to the peer (batched per cannelloni's timeout rule on UDP); frames from the peer go to
// the bus in the order they arrived. Single-threaded; request_stop()/request_stats() may be called
// from a signal handler or another thread.
#pragma once

#include <atomic>
#include <cstdio>
#include <memory>

#include "shared/bus/pollable_port.hpp"
#include "tools/canbridge/bridge_config.hpp"
#include "tools/canbridge/bridge_stats.hpp"
#include "tools/canbridge/frame_queue.hpp"
#include "tools/canbridge/net_link.hpp"

namespace muitare::canbridge {

class Bridge {
 public:
  // Opens the bus and the link; null with the reason in `error`. `log` gets events and statistics.
  static std::unique_ptr<Bridge> open(const BridgeConfig& config, FILE* log, bus::ErrorText* error);
  ~Bridge();
  Bridge(const Bridge&) = delete;
  Bridge& operator=(const Bridge&) = delete;

  // Runs until request_stop(); sends what is queued before returning.
  void run();
  // One round: waits at most timeout_ms for the bus, the link or a request.
  void run_once(int timeout_ms);

  void request_stop();   // async-signal-safe
  void request_stats();  // async-signal-safe: prints a stats line at the next round
  bool stop_requested() const { return stop_.load(std::memory_order_relaxed); }

  const BridgeStats& stats() const { return stats_; }
  void print_stats();
  sockaddr_in local_address() const { return link_->local_address(); }

 private:
  Bridge(const BridgeConfig& config, FILE* log, std::unique_ptr<bus::PollablePort> port, int wake_fd);
  void read_bus(TimeUs now_us);
  void write_bus();

  BridgeConfig config_;
  FILE* log_;
  std::unique_ptr<bus::PollablePort> port_;
  std::unique_ptr<NetLink> link_;
  int wake_fd_;
  BridgeStats stats_{};
  FrameQueue to_net_;
  FrameQueue to_bus_;
  TimeUs next_stats_us_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<bool> stats_wanted_{false};
};

}  // namespace muitare::canbridge
