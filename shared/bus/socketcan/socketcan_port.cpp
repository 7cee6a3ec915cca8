#include "shared/bus/socketcan/socketcan_port.hpp"

#include <errno.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>

#include "shared/bus/fd_send.hpp"
#include "shared/bus/frame_check.hpp"

namespace muitare::bus {
namespace {

bool set_int_option(int fd, int level, int name, int value) {
  return ::setsockopt(fd, level, name, &value, sizeof(value)) == 0;
}

}  // namespace

SocketCanPort::SocketCanPort(int fd, int mtu, const char* ifname, const PortOptions& options)
    : fd_(fd), mtu_(mtu), options_(options) {
  std::snprintf(ifname_, sizeof(ifname_), "%s", ifname);
}

void SocketCanPort::mark_lost() {
  if (!lost_) ++losses_;
  lost_ = true;
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  kernel_drops_ = 0;
  last_attempt_us_ = monotonic_now_us();
}

bool SocketCanPort::try_reopen() {
  if (!lost_) return true;
  const TimeUs now = monotonic_now_us();
  if (now - last_attempt_us_ < kReopenIntervalUs) return false;
  last_attempt_us_ = now;
  std::unique_ptr<SocketCanPort> fresh = open(ifname_, options_, nullptr);
  if (!fresh) return false;
  fd_ = fresh->fd_;
  mtu_ = fresh->mtu_;
  fresh->fd_ = -1;
  lost_ = false;
  ++reopens_;
  return true;
}

SocketCanPort::~SocketCanPort() {
  if (fd_ >= 0) ::close(fd_);
}

std::unique_ptr<SocketCanPort> SocketCanPort::open(const char* ifname, const PortOptions& options,
                                                   ErrorText* error) {
  if (ifname == nullptr || ifname[0] == '\0' || std::strlen(ifname) >= IFNAMSIZ) {
    MUITARE_BUS_ERROR(error, "socketcan: interface name must have 1..%d characters", IFNAMSIZ - 1);
    return nullptr;
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int e = errno;
    if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT) {
      MUITARE_BUS_ERROR(error,
                        "socketcan:%s: this kernel has no CAN support (socket(PF_CAN): %s); use the userspace "
                        "bus (bus:NAME with muitare-canbus NAME, or tools/vcan-up) or a real kernel in a VM "
                        "(make vcan-vm)",
                        ifname, strerror(e));
    } else {
      MUITARE_BUS_ERROR(error, "socketcan:%s: socket(PF_CAN, SOCK_RAW, CAN_RAW) failed: %s", ifname, strerror(e));
    }
    return nullptr;
  }
  const unsigned index = if_nametoindex(ifname);
  if (index == 0) {
    MUITARE_BUS_ERROR(error, "socketcan:%s: no such interface (create it: tools/vcan-up, or ip link add dev %s type vcan)",
                      ifname, ifname);
    ::close(fd);
    return nullptr;
  }
  ifreq ifr{};
  std::snprintf(ifr.ifr_name, IFNAMSIZ, "%s", ifname);
  int mtu = CAN_MTU;
  if (::ioctl(fd, SIOCGIFMTU, &ifr) == 0) mtu = ifr.ifr_mtu;
  if (mtu != static_cast<int>(CAN_MTU) && mtu != static_cast<int>(CANFD_MTU)) {
    MUITARE_BUS_ERROR(error, "socketcan:%s: interface MTU %d is not a CAN MTU (16 or 72)", ifname, mtu);
    ::close(fd);
    return nullptr;
  }
  // FD frames are enabled on the socket even on a classic interface: receiving then still works,
  // and an FD send fails visibly (kError) instead of being truncated.
  bool ok = set_int_option(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, 1);
  const can_err_mask_t err_mask = CAN_ERR_MASK;
  ok = ok && ::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) == 0;
  ok = ok && set_int_option(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, options.receive_own ? 1 : 0);
  ok = ok && set_int_option(fd, SOL_SOCKET, SO_RXQ_OVFL, 1);
  if (!ok) {
    MUITARE_BUS_ERROR(error, "socketcan:%s: setsockopt failed: %s", ifname, strerror(errno));
    ::close(fd);
    return nullptr;
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    MUITARE_BUS_ERROR(error, "socketcan:%s: bind failed: %s", ifname, strerror(errno));
    ::close(fd);
    return nullptr;
  }
  std::unique_ptr<SocketCanPort> port(new SocketCanPort(fd, mtu, ifname, options));
  if (port->set_filters(options.filters, options.filter_count, error) != Status::kOk) return nullptr;
  return port;
}

Status SocketCanPort::set_filters(const can_filter* filters, size_t count, ErrorText* error) {
  if (count > PortOptions::kMaxFilters) {
    MUITARE_BUS_ERROR(error, "socketcan: at most %zu filters", PortOptions::kMaxFilters);
    return Status::kInvalidArgument;
  }
  int rc;
  if (count == 0) {
    // The kernel default: one filter that accepts everything.
    const can_filter all{0, 0};
    rc = ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, &all, sizeof(all));
  } else {
    rc = ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, filters, static_cast<socklen_t>(count * sizeof(can_filter)));
  }
  if (rc != 0) {
    last_errno_ = errno;
    MUITARE_BUS_ERROR(error, "socketcan: CAN_RAW_FILTER failed: %s", strerror(errno));
    return Status::kIoError;
  }
  for (size_t i = 0; i < count; ++i) options_.filters[i] = filters[i];
  options_.filter_count = static_cast<uint8_t>(count);
  return Status::kOk;
}

can::SendResult SocketCanPort::send(const can::Frame& frame, TimeUs deadline_us) {
  if (!try_reopen()) {
    ++counters_.errors;
    last_errno_ = ENODEV;
    return can::SendResult::kError;
  }
  const bool fd = can::is_fd(frame);
  if (!frame_is_valid(frame) || (fd && mtu_ != static_cast<int>(CANFD_MTU))) {
    ++counters_.errors;
    last_errno_ = EINVAL;
    return can::SendResult::kError;
  }
  // A classic frame goes out as a struct can_frame (16 bytes): what a classic interface accepts.
  can_frame classic{};
  const void* data = &frame;
  size_t size = CANFD_MTU;
  if (!fd) {
    classic.can_id = frame.can_id;
    classic.len = frame.len;
    std::memcpy(classic.data, frame.data, frame.len);
    data = &classic;
    size = CAN_MTU;
  }
  int err = 0;
  const can::SendResult r = send_packet_until(fd_, data, size, deadline_us, &err);
  if (r == can::SendResult::kSent) ++counters_.tx_frames;
  if (r == can::SendResult::kNoSpace) ++counters_.tx_overflows;
  if (r == can::SendResult::kError) {
    ++counters_.errors;
    last_errno_ = err;
    if (err == ENODEV || err == ENXIO) mark_lost();  // the interface is gone; the socket is unbound
  }
  return r;
}

can::ReceiveResult SocketCanPort::receive(can::Frame& out, TimeUs* timestamp_us) {
  if (!try_reopen()) return can::ReceiveResult::kError;
  for (;;) {
    can::Frame frame{};
    iovec iov{&frame, sizeof(frame)};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return can::ReceiveResult::kEmpty;
      if (errno == EINTR) continue;
      last_errno_ = errno;
      ++counters_.errors;
      if (last_errno_ == ENODEV || last_errno_ == ENXIO) mark_lost();
      return can::ReceiveResult::kError;
    }
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
        uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(c), sizeof(drops));
        counters_.rx_overflows += static_cast<uint32_t>(drops - kernel_drops_);
        kernel_drops_ = drops;
      }
    }
    if (n == static_cast<ssize_t>(CAN_MTU)) {
      // struct can_frame: bytes 5..7 are __pad/__res0/len8_dlc, not FD flags.
      frame.flags = 0;
      frame.__res0 = 0;
      frame.__res1 = 0;
    } else if (n != static_cast<ssize_t>(CANFD_MTU)) {
      ++counters_.errors;
      continue;
    }
    if ((frame.can_id & CAN_ERR_FLAG) != 0) {
      ++error_frames_;
      ++counters_.errors;
      if (!options_.deliver_error_frames) continue;
    }
    out = frame;
    ++counters_.rx_frames;
    if (timestamp_us != nullptr) *timestamp_us = monotonic_now_us();
    return can::ReceiveResult::kFrame;
  }
}

}  // namespace muitare::bus
