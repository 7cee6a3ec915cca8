// The userspace CAN bus: the core of the `muitare-canbus NAME` process, with vcan semantics for
// kernels without CAN. Every frame a client sends is delivered whole and in order to every other
// client (and to the sender too when it asked for its own messages); all clients see one order.
// Clients come and go at any time. Delivery never blocks: a client that does not read fills its
// bounded queue, after which frames for it are discarded and counted (per client). Each client's
// filters (sent in its hello) are applied before queueing, so that queue holds only frames it wants.
// Single-threaded: run() / run_once() do all the work; request_stop() may be called from anywhere.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include "shared/bus/error_text.hpp"
#include "shared/can/can_frame.hpp"
#include "shared/core/status.hpp"

namespace muitare::bus {

struct BusServerConfig {
  size_t client_queue_frames = 8192;  // frames held per slow client before discarding (about 0.6 MB)
  size_t max_clients = 64;
};

struct BusClientStats {
  uint64_t id = 0;                // 1, 2, ... in order of joining
  bool receive_own = false;
  uint64_t frames_in = 0;         // frames this client sent to the bus
  uint64_t frames_out = 0;        // frames handed to this client
  uint64_t filtered = 0;          // frames its filters refused (never queued for it)
  uint64_t discarded = 0;         // frames for this client thrown away because it did not read
  uint64_t queued = 0;            // frames waiting in the bus for this client now
  uint64_t malformed = 0;         // packets from this client that were not a valid frame
};

struct BusServerStats {
  uint64_t frames = 0;            // valid frames put on the bus
  uint64_t deliveries = 0;        // frames handed to clients (a frame to 3 readers counts 3)
  uint64_t discarded = 0;         // over all clients, see BusClientStats::discarded
  uint64_t malformed = 0;
  uint64_t clients_joined = 0;
  uint64_t clients_left = 0;
  uint64_t clients_refused = 0;   // over max_clients
};

class BusServer {
 public:
  // Binds the bus `name` (a valid bus name); fails if a bus of that name already runs.
  static std::unique_ptr<BusServer> open(const char* name, const BusServerConfig& config, ErrorText* error);
  ~BusServer();
  BusServer(const BusServer&) = delete;
  BusServer& operator=(const BusServer&) = delete;

  // Handles whatever is ready, waiting at most timeout_ms for something to happen. kIoError only
  // when the bus itself cannot go on (its listening socket failed).
  Status run_once(int timeout_ms);
  // Runs until request_stop() (or a signal that interrupts it and sets the flag through request_stop()).
  Status run();
  // Thread- and async-signal-safe.
  void request_stop();
  bool stop_requested() const { return stop_.load(std::memory_order_relaxed); }

  size_t client_count() const { return client_count_.load(std::memory_order_relaxed); }
  const BusServerStats& stats() const { return stats_; }
  // Stats of the clients connected now and of those that left (in joining order).
  std::vector<BusClientStats> client_stats() const;

 private:
  struct Client;
  BusServer(int listen_fd, int wake_fd, const BusServerConfig& config);
  void accept_clients();
  void read_client(Client& c);
  void broadcast(const can::Frame& frame, const Client& from);
  void deliver(Client& c, const can::Frame& frame);
  void flush(Client& c);
  void remove_dead_clients();

  int listen_fd_;
  int wake_fd_;
  BusServerConfig config_;
  std::vector<std::unique_ptr<Client>> clients_;
  std::vector<BusClientStats> departed_;
  BusServerStats stats_{};
  uint64_t next_client_id_ = 1;
  std::atomic<bool> stop_{false};
  std::atomic<size_t> client_count_{0};
};

}  // namespace muitare::bus
