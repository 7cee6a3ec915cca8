// A port on the userspace bus `bus:NAME` (the `muitare-canbus NAME` process). Same semantics as a
// CAN_RAW socket on vcan: frames from every other client, own frames only when asked, filters.
// When the bus process goes away the port says so (kError, disconnected()) and then reconnects by
// itself, trying at most every kReconnectIntervalUs from inside send()/receive(): a restarted bus is
// joined again without the owner doing anything (frames in between are lost, as on a bus that was
// off). Disconnects and reconnects are counted so the owner can log them. While disconnected,
// poll_fd() is -1, which poll() ignores: wait_readable() then just waits out its timeout.
#pragma once

#include <memory>

#include "shared/bus/error_text.hpp"
#include "shared/bus/pollable_port.hpp"
#include "shared/bus/port_options.hpp"

namespace muitare::bus {

class UserspaceBusPort final : public PollablePort {
 public:
  // Null when no bus of that name runs (or the OS refuses), with the reason in `error`.
  static std::unique_ptr<UserspaceBusPort> open(const char* name, const PortOptions& options, ErrorText* error);
  ~UserspaceBusPort() override;
  UserspaceBusPort(const UserspaceBusPort&) = delete;
  UserspaceBusPort& operator=(const UserspaceBusPort&) = delete;

  can::SendResult send(const can::Frame& frame, TimeUs deadline_us) override;
  can::ReceiveResult receive(can::Frame& out, TimeUs* timestamp_us) override;
  const can::PortCounters& counters() const override { return counters_; }
  int poll_fd() const override { return fd_; }

  // True while the bus process is away (calls fail with kError until a reconnect succeeds).
  bool disconnected() const { return disconnected_; }
  uint64_t filtered_out() const { return filtered_out_; }
  uint64_t disconnects() const { return disconnects_; }  // times the bus went away
  uint64_t reconnects() const { return reconnects_; }    // times it was joined again

  static constexpr TimeUs kReconnectIntervalUs = 100000;

 private:
  UserspaceBusPort(int fd, const char* name, const PortOptions& options);
  static int connect_bus(const char* name, const PortOptions& options, ErrorText* error);
  void mark_disconnected();
  // Tries to join the bus again when disconnected and the interval has passed; true when connected.
  bool try_reconnect();

  // Frames read ahead by one recvmmsg() (a system call per batch, not per frame), handed out in order.
  static constexpr int kBatch = 32;
  bool refill();

  int fd_;
  char name_[64] = {};
  PortOptions options_;
  uint64_t disconnects_ = 0;
  uint64_t reconnects_ = 0;
  TimeUs last_attempt_us_ = 0;
  can::PortCounters counters_{};
  bool disconnected_ = false;
  uint64_t filtered_out_ = 0;
  can::Frame batch_[kBatch];
  int batch_next_ = 0;
  int batch_count_ = 0;
  bool eof_after_batch_ = false;  // the bus closed the connection after the frames in batch_
};

}  // namespace muitare::bus
