// A Linux SocketCAN port: one CAN_RAW socket bound to a named interface, CAN FD frames enabled,
// kernel acceptance filters, error frames counted, optional own-message echo.
// On a kernel without CAN, open() fails and says so (this project's dev machines: see docs/buses.md).
#pragma once

#include <cstddef>
#include <memory>

#include "shared/bus/error_text.hpp"
#include "shared/bus/pollable_port.hpp"
#include "shared/bus/port_options.hpp"
#include "shared/core/status.hpp"

namespace muitare::bus {

class SocketCanPort final : public PollablePort {
 public:
  // Null on failure, with the reason in `error`.
  static std::unique_ptr<SocketCanPort> open(const char* ifname, const PortOptions& options, ErrorText* error);
  ~SocketCanPort() override;
  SocketCanPort(const SocketCanPort&) = delete;
  SocketCanPort& operator=(const SocketCanPort&) = delete;

  // A frame larger than the interface MTU (an FD frame on a classic interface) is kError.
  can::SendResult send(const can::Frame& frame, TimeUs deadline_us) override;
  can::ReceiveResult receive(can::Frame& out, TimeUs* timestamp_us) override;
  const can::PortCounters& counters() const override { return counters_; }
  int poll_fd() const override { return fd_; }

  // Replaces the kernel filters (zero filters: receive everything).
  Status set_filters(const can_filter* filters, size_t count, ErrorText* error);
  bool interface_is_fd() const { return mtu_ == CANFD_MTU; }
  uint64_t error_frames() const { return error_frames_; }
  int last_errno() const { return last_errno_; }

 private:
  SocketCanPort(int fd, int mtu, const PortOptions& options);

  int fd_;
  int mtu_;
  PortOptions options_;
  can::PortCounters counters_{};
  uint64_t error_frames_ = 0;
  uint32_t kernel_drops_ = 0;  // SO_RXQ_OVFL: frames the kernel dropped because this socket was full
  int last_errno_ = 0;
};

}  // namespace muitare::bus
