// UDP link: cannelloni datagrams to one peer, from the hosts of the allow-list.
#include <arpa/inet.h>
#include <errno.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <vector>

#include "tools/canbridge/net_link.hpp"

namespace muitare::canbridge {
namespace {

class UdpLink final : public NetLink {
 public:
  UdpLink(int fd, const BridgeConfig& config, BridgeStats& stats)
      : fd_(fd), config_(config), stats_(stats), tx_(config.max_datagram), rx_(kMaxDatagram + 1),
        decoded_(kMaxFramesPerDatagram) {
    if (config.allow.empty()) allow_.add(config.peer.sin_addr);
    else allow_ = config.allow;
  }
  ~UdpLink() override { ::close(fd_); }

  size_t poll_fds(pollfd* out) const override {
    out[0] = pollfd{fd_, static_cast<short>(POLLIN | (blocked_ ? POLLOUT : 0)), 0};
    return 1;
  }

  void on_ready(const pollfd* fds, size_t n, TimeUs now_us, FrameQueue& to_bus) override {
    if (n < 1) return;
    if ((fds[0].revents & POLLOUT) != 0) blocked_ = false;
    if ((fds[0].revents & (POLLIN | POLLERR)) == 0) return;
    // A bounded number per round so the bus side is served too under a flood.
    for (int i = 0; i < 256; ++i) {
      sockaddr_in from{};
      iovec iov{rx_.data(), rx_.size()};
      alignas(cmsghdr) char control[CMSG_SPACE(sizeof(uint32_t))];
      msghdr msg{};
      msg.msg_name = &from;
      msg.msg_namelen = sizeof(from);
      msg.msg_iov = &iov;
      msg.msg_iovlen = 1;
      msg.msg_control = control;
      msg.msg_controllen = sizeof(control);
      const ssize_t got = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
      if (got < 0) return;  // EAGAIN, or an ICMP error reported on the socket: nothing to read
      for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
          uint32_t dropped = 0;  // the kernel's running count of datagrams this socket had no room for
          std::memcpy(&dropped, CMSG_DATA(c), sizeof(dropped));
          stats_.net_rx_overflows = dropped;
        }
      }
      if (from.sin_family != AF_INET || !allow_.allows(from.sin_addr)) {
        ++stats_.not_allowed;
        continue;
      }
      const size_t size = static_cast<size_t>(got);
      if (size > kMaxDatagram) {  // cannot be a datagram we could parse whole
        stats_.count_malformed(DecodeError::kTrailingBytes);
        continue;
      }
      const DatagramResult r = decode_datagram(rx_.data(), size, decoded_.data(), decoded_.size());
      if (r.error != DecodeError::kNone) {
        stats_.count_malformed(r.error);
        continue;
      }
      ++stats_.net_rx_datagrams;
      count_sequence(r.sequence);
      stats_.net_rx_frames += r.count;
      for (uint16_t k = 0; k < r.count; ++k)
        if (!to_bus.push(decoded_[k], now_us)) ++stats_.dropped_to_bus;
    }
  }

  void flush(FrameQueue& to_net, TimeUs now_us, bool force) override {
    while (!to_net.empty() && !blocked_) {
      // Fill one datagram from the front of the queue; frames leave the queue only once sent.
      DatagramBuilder b(tx_.data(), tx_.size());
      b.reset(sequence_);
      size_t n = 0;
      while (n < to_net.size() && b.add(to_net.at(n).frame)) ++n;
      const bool full = n < to_net.size();
      const bool due = force || now_us >= to_net.front().enqueued_us + config_.batch_timeout_us;
      if (!full && !due) return;  // cannelloni's rule: a full datagram, or the timeout
      const ssize_t sent = ::sendto(fd_, b.data(), b.size(), MSG_DONTWAIT,
                                    reinterpret_cast<const sockaddr*>(&config_.peer), sizeof(config_.peer));
      if (sent < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)) {
        // The socket's send buffer is full (on loopback: the peer has not read yet). The frames
        // stay queued until POLLOUT; the bounded queue counts what overflows meanwhile.
        blocked_ = true;
        return;
      }
      if (sent == static_cast<ssize_t>(b.size())) {
        ++stats_.net_tx_datagrams;
        stats_.net_tx_frames += n;
      } else {
        // No peer listening (ICMP port unreachable reported here), a full socket buffer, no route:
        // the datagram is lost like a lost packet, counted; the bridge keeps sending.
        ++stats_.net_tx_errors;
        stats_.net_tx_lost += n;
      }
      ++sequence_;
      for (size_t k = 0; k < n; ++k) to_net.pop();
    }
  }

  void tick(TimeUs) override {}

  TimeUs next_deadline(const FrameQueue& to_net) const override {
    return to_net.empty() || blocked_ ? kNever : to_net.front().enqueued_us + config_.batch_timeout_us;
  }
  bool ready() const override { return true; }
  sockaddr_in local_address() const override {
    sockaddr_in a{};
    socklen_t len = sizeof(a);
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    return a;
  }

 private:
  void count_sequence(uint8_t seq) {
    if (have_sequence_) {
      const uint8_t ahead = static_cast<uint8_t>(seq - (last_sequence_ + 1));
      if (ahead >= 128) {  // behind the last one: late (reordered) or duplicated
        ++stats_.seq_out_of_order;
        return;
      }
      stats_.seq_gaps += ahead;
    }
    have_sequence_ = true;
    last_sequence_ = seq;
  }

  int fd_;
  BridgeConfig config_;
  BridgeStats& stats_;
  AllowList allow_;
  std::vector<uint8_t> tx_;
  std::vector<uint8_t> rx_;
  std::vector<can::Frame> decoded_;
  uint8_t sequence_ = 0;
  bool blocked_ = false;  // the last send found the socket full: wait for POLLOUT
  bool have_sequence_ = false;
  uint8_t last_sequence_ = 0;
};

}  // namespace

std::unique_ptr<NetLink> open_udp_link(const BridgeConfig& config, BridgeStats& stats, bus::ErrorText* error) {
  if (!config.has_peer || !config.has_listen) {
    MUITARE_BUS_ERROR(error, "UDP needs --peer HOST:PORT and --listen [ADDR:]PORT");
    return nullptr;
  }
  if (config.max_datagram <= kHeaderSize + kMaxEncodedFrame || config.max_datagram > kMaxDatagram) {
    MUITARE_BUS_ERROR(error, "--max-datagram must be %zu..%zu bytes", kHeaderSize + kMaxEncodedFrame + 1, kMaxDatagram);
    return nullptr;
  }
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) {
    MUITARE_BUS_ERROR(error, "socket(): %s", std::strerror(errno));
    return nullptr;
  }
  // Room for bursts in both directions (the kernel caps this at net.core.[rw]mem_max).
  const int buf = 2 << 20;
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buf, sizeof(buf));
  ::setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &buf, sizeof(buf));
  const int one = 1;  // datagrams dropped for lack of receive room are reported (net_rx_overflows)
  ::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof(one));
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&config.listen), sizeof(config.listen)) != 0) {
    char a[32];
    MUITARE_BUS_ERROR(error, "cannot bind UDP %s: %s", format_address(config.listen, a, sizeof(a)), std::strerror(errno));
    ::close(fd);
    return nullptr;
  }
  return std::make_unique<UdpLink>(fd, config, stats);
}

}  // namespace muitare::canbridge
