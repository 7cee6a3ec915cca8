#include "shared/bus/userspace/userspace_port.hpp"

#include <errno.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>

#include "shared/bus/fd_send.hpp"
#include "shared/bus/frame_check.hpp"
#include "shared/bus/userspace/wire.hpp"

namespace muitare::bus {

UserspaceBusPort::~UserspaceBusPort() {
  if (fd_ >= 0) ::close(fd_);
}

UserspaceBusPort::UserspaceBusPort(int fd, const char* name, const PortOptions& options)
    : fd_(fd), options_(options) {
  std::snprintf(name_, sizeof(name_), "%s", name);
}

int UserspaceBusPort::connect_bus(const char* name, const PortOptions& options, ErrorText* error) {
  const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    MUITARE_BUS_ERROR(error, "bus:%s: socket(AF_UNIX, SOCK_SEQPACKET) failed: %s", name, strerror(errno));
    return -1;
  }
  sockaddr_un addr{};
  const socklen_t len = userspace::make_socket_address(name, addr);
  int rc;
  do {
    rc = ::connect(fd, reinterpret_cast<sockaddr*>(&addr), len);
  } while (rc != 0 && errno == EINTR);
  if (rc != 0) {
    const int e = errno;
    if (e == ECONNREFUSED || e == ENOENT) {
      MUITARE_BUS_ERROR(error, "bus:%s: no userspace bus of that name is running (start it: muitare-canbus %s, "
                        "or tools/vcan-up)", name, name);
    } else {
      MUITARE_BUS_ERROR(error, "bus:%s: connect failed: %s", name, strerror(e));
    }
    ::close(fd);
    return -1;
  }
  static_assert(PortOptions::kMaxFilters == userspace::kMaxHelloFilters, "every port filter fits in the hello");
  userspace::HelloPacket hello;
  hello.head.flags = options.receive_own ? userspace::kHelloReceiveOwn : 0;
  hello.head.filter_count = options.filter_count;
  for (size_t i = 0; i < options.filter_count; ++i) hello.filters[i] = options.filters[i];
  const size_t size = userspace::hello_size(options.filter_count);
  if (::send(fd, &hello, size, MSG_NOSIGNAL) != static_cast<ssize_t>(size)) {
    MUITARE_BUS_ERROR(error, "bus:%s: greeting the bus failed: %s", name, strerror(errno));
    ::close(fd);
    return -1;
  }
  return fd;
}

std::unique_ptr<UserspaceBusPort> UserspaceBusPort::open(const char* name, const PortOptions& options,
                                                         ErrorText* error) {
  const int fd = connect_bus(name, options, error);
  if (fd < 0) return nullptr;
  return std::unique_ptr<UserspaceBusPort>(new UserspaceBusPort(fd, name, options));
}

void UserspaceBusPort::mark_disconnected() {
  if (!disconnected_) ++disconnects_;
  disconnected_ = true;
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  batch_next_ = batch_count_ = 0;
  eof_after_batch_ = false;
  last_attempt_us_ = monotonic_now_us();  // the first attempt one interval after the loss
}

bool UserspaceBusPort::try_reconnect() {
  if (!disconnected_) return true;
  const TimeUs now = monotonic_now_us();
  if (now - last_attempt_us_ < kReconnectIntervalUs) return false;
  last_attempt_us_ = now;
  const int fd = connect_bus(name_, options_, nullptr);
  if (fd < 0) return false;
  fd_ = fd;
  disconnected_ = false;
  ++reconnects_;
  return true;
}

can::SendResult UserspaceBusPort::send(const can::Frame& frame, TimeUs deadline_us) {
  if (!try_reconnect() || !frame_is_valid(frame)) {
    ++counters_.errors;
    return can::SendResult::kError;
  }
  int err = 0;
  const can::SendResult r = send_packet_until(fd_, &frame, sizeof(frame), deadline_us, &err);
  switch (r) {
    case can::SendResult::kSent: ++counters_.tx_frames; break;
    case can::SendResult::kNoSpace: ++counters_.tx_overflows; break;
    case can::SendResult::kError:
      ++counters_.errors;
      if (err == EPIPE || err == ECONNRESET || err == ENOTCONN) mark_disconnected();
      break;
  }
  return r;
}

bool UserspaceBusPort::refill() {
  mmsghdr msgs[kBatch];
  iovec iov[kBatch];
  std::memset(msgs, 0, sizeof(msgs));
  for (int i = 0; i < kBatch; ++i) {
    iov[i] = {&batch_[i], sizeof(can::Frame)};
    msgs[i].msg_hdr.msg_iov = &iov[i];
    msgs[i].msg_hdr.msg_iovlen = 1;
  }
  int got;
  do {
    got = ::recvmmsg(fd_, msgs, kBatch, MSG_DONTWAIT, nullptr);
  } while (got < 0 && errno == EINTR);
  batch_next_ = 0;
  batch_count_ = 0;
  if (got < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK) return false;
    ++counters_.errors;
    if (errno == ECONNRESET || errno == ENOTCONN) mark_disconnected();
    return false;
  }
  // Keep the valid frames, in order; a zero-length read is the end of the connection.
  for (int i = 0; i < got; ++i) {
    if (msgs[i].msg_len == 0) {
      eof_after_batch_ = true;
      break;
    }
    if (msgs[i].msg_len != sizeof(can::Frame) || (msgs[i].msg_hdr.msg_flags & MSG_TRUNC) != 0 ||
        !frame_is_valid(batch_[i])) {
      ++counters_.errors;
      continue;
    }
    if (batch_count_ != i) batch_[batch_count_] = batch_[i];
    ++batch_count_;
  }
  return true;
}

can::ReceiveResult UserspaceBusPort::receive(can::Frame& out, TimeUs* timestamp_us) {
  for (;;) {
    if (batch_next_ == batch_count_) {
      if (eof_after_batch_) {  // the bus process closed the connection (it stopped)
        mark_disconnected();
        ++counters_.errors;
        return can::ReceiveResult::kError;
      }
      if (!try_reconnect()) return can::ReceiveResult::kError;
      if (!refill()) return disconnected_ ? can::ReceiveResult::kError : can::ReceiveResult::kEmpty;
      continue;
    }
    const can::Frame& frame = batch_[batch_next_++];
    // The bus has applied the filters already; this check only keeps the port's promise if it did not.
    if (!filters_accept(options_.filters, options_.filter_count, frame.can_id)) {
      ++filtered_out_;
      continue;
    }
    out = frame;
    ++counters_.rx_frames;
    if (timestamp_us != nullptr) *timestamp_us = monotonic_now_us();
    return can::ReceiveResult::kFrame;
  }
}

}  // namespace muitare::bus
