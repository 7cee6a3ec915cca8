// A Linux SocketCAN port: one CAN_RAW socket bound to a named interface, CAN FD frames enabled,
// kernel acceptance filters, error frames counted, optional own-message echo.
// On a kernel without CAN, open() fails and says so (this project's dev machines: see docs/buses.md).
// When the interface disappears (a USB adapter unplugged, a vcan deleted) the kernel unbinds the socket
// (ENODEV): the port then says so (kError, interface_lost()) and re-opens the interface by name by itself,
// trying at most every kReopenIntervalUs from inside send()/receive(), counted. An interface that only
// goes down and up again keeps its socket (one ENETDOWN error, counted). While lost, poll_fd() is -1.
#pragma once

#include <net/if.h>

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
  bool interface_lost() const { return lost_; }
  uint64_t losses() const { return losses_; }   // times the interface went away
  uint64_t reopens() const { return reopens_; }  // times it was opened again

  static constexpr TimeUs kReopenIntervalUs = 100000;

 private:
  SocketCanPort(int fd, int mtu, const char* ifname, const PortOptions& options);
  void mark_lost();
  bool try_reopen();  // true when the port is usable (not lost, or re-opened now)

  int fd_;
  int mtu_;
  PortOptions options_;
  can::PortCounters counters_{};
  uint64_t error_frames_ = 0;
  uint32_t kernel_drops_ = 0;  // SO_RXQ_OVFL: frames the kernel dropped because this socket was full
  int last_errno_ = 0;
  char ifname_[IFNAMSIZ] = {};
  bool lost_ = false;
  uint64_t losses_ = 0;
  uint64_t reopens_ = 0;
  TimeUs last_attempt_us_ = 0;
};

}  // namespace muitare::bus
