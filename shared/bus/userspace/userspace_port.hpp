// A port on the userspace bus `bus:NAME` (the `muitare-canbus NAME` process). Same semantics as a
// CAN_RAW socket on vcan: frames from every other client, own frames only when asked, filters.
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

  // True once the bus process went away (every later call fails with kError).
  bool disconnected() const { return disconnected_; }
  uint64_t filtered_out() const { return filtered_out_; }

 private:
  UserspaceBusPort(int fd, const PortOptions& options) : fd_(fd), options_(options) {}

  // Frames read ahead by one recvmmsg() (a system call per batch, not per frame), handed out in order.
  static constexpr int kBatch = 32;
  bool refill();

  int fd_;
  PortOptions options_;
  can::PortCounters counters_{};
  bool disconnected_ = false;
  uint64_t filtered_out_ = 0;
  can::Frame batch_[kBatch];
  int batch_next_ = 0;
  int batch_count_ = 0;
  bool eof_after_batch_ = false;  // the bus closed the connection after the frames in batch_
};

}  // namespace muitare::bus
