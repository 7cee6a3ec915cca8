// TCP link, cannelloni's TCP protocol version 1: both sides send "CANNELLONIv1", then frames as a
// byte stream. Client (--peer): connects, and reconnects every reconnect_ms after the peer goes away.
// Server (--listen): accepts one peer at a time; a new allowed connection replaces the current one
// (a restarted peer reconnects before its old connection has timed out).
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>
#include <vector>

#include "tools/canbridge/net_link.hpp"

namespace muitare::canbridge {
namespace {

constexpr size_t kOutBytes = 64 * 1024;  // bytes waiting for the socket; frames wait in the queue
constexpr TimeUs kConnectTimeoutUs = 3'000'000;

void tune_connection(int fd) {
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
  // Notice a dead peer that never sent FIN/RST (as cannelloni: probe after idle, a few misses).
  const int idle = 5, interval = 2, count = 3;
  ::setsockopt(fd, SOL_SOCKET, SO_KEEPALIVE, &one, sizeof(one));
  ::setsockopt(fd, IPPROTO_TCP, TCP_KEEPIDLE, &idle, sizeof(idle));
  ::setsockopt(fd, IPPROTO_TCP, TCP_KEEPINTVL, &interval, sizeof(interval));
  ::setsockopt(fd, IPPROTO_TCP, TCP_KEEPCNT, &count, sizeof(count));
}

class TcpLink final : public NetLink {
 public:
  enum class State : uint8_t { kDisconnected, kConnecting, kNegotiating, kReady };

  TcpLink(int listen_fd, const BridgeConfig& config, BridgeStats& stats, FILE* log)
      : listen_fd_(listen_fd), config_(config), stats_(stats), log_(log), out_(kOutBytes), in_(kOutBytes) {
    if (config.allow.empty() && config.has_peer) allow_.add(config.peer.sin_addr);
    else allow_ = config.allow;
  }
  ~TcpLink() override {
    if (fd_ >= 0) ::close(fd_);
    if (listen_fd_ >= 0) ::close(listen_fd_);
  }

  size_t poll_fds(pollfd* out) const override {
    size_t n = 0;
    if (listen_fd_ >= 0) out[n++] = pollfd{listen_fd_, POLLIN, 0};
    if (fd_ >= 0) {
      short events = 0;
      if (state_ == State::kConnecting) events = POLLOUT;
      else events = static_cast<short>(POLLIN | (out_end_ > out_begin_ ? POLLOUT : 0));
      out[n++] = pollfd{fd_, events, 0};
    }
    return n;
  }

  void on_ready(const pollfd* fds, size_t n, TimeUs now_us, FrameQueue& to_bus) override {
    for (size_t i = 0; i < n; ++i) {
      if (fds[i].revents == 0) continue;
      if (fds[i].fd == listen_fd_) accept_peers(now_us);
      else if (fds[i].fd == fd_) on_connection(fds[i].revents, now_us, to_bus);
    }
  }

  void flush(FrameQueue& to_net, TimeUs now_us, bool) override {
    if (state_ != State::kReady) {
      stats_.dropped_no_peer += to_net.clear();  // no peer: like a bus with nobody listening
      return;
    }
    compact();
    while (!to_net.empty() && out_.size() - out_end_ >= kMaxEncodedFrame) {
      out_end_ += encode_frame(to_net.front().frame, out_.data() + out_end_);
      to_net.pop();
      ++stats_.net_tx_frames;
    }
    write_out(now_us);
  }

  void tick(TimeUs now_us) override {
    if (!config_.has_peer) return;
    if (state_ == State::kDisconnected && now_us >= next_attempt_us_) start_connect(now_us);
    else if (state_ == State::kConnecting && now_us >= connect_deadline_us_) fail_connect(now_us, "timed out");
  }

  TimeUs next_deadline(const FrameQueue&) const override {
    if (!config_.has_peer) return kNever;
    if (state_ == State::kDisconnected) return next_attempt_us_;
    if (state_ == State::kConnecting) return connect_deadline_us_;
    return kNever;
  }
  bool ready() const override { return state_ == State::kReady; }
  sockaddr_in local_address() const override {
    sockaddr_in a{};
    socklen_t len = sizeof(a);
    if (listen_fd_ >= 0) ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&a), &len);
    return a;
  }

 private:
  void log(const char* what, const sockaddr_in& who) {
    char a[32];
    std::fprintf(log_, "muitare-canbridge: tcp %s %s\n", what, format_address(who, a, sizeof(a)));
    std::fflush(log_);
  }

  void start_connect(TimeUs now_us) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (fd_ < 0) {
      fail_connect(now_us, std::strerror(errno));
      return;
    }
    tune_connection(fd_);
    peer_ = config_.peer;
    const int rc = ::connect(fd_, reinterpret_cast<const sockaddr*>(&config_.peer), sizeof(config_.peer));
    if (rc == 0) {
      begin_negotiation();
    } else if (errno == EINPROGRESS) {
      state_ = State::kConnecting;
      connect_deadline_us_ = now_us + kConnectTimeoutUs;
    } else {
      fail_connect(now_us, std::strerror(errno));
    }
  }

  void fail_connect(TimeUs now_us, const char* why) {
    ++stats_.connect_failures;
    if (!quiet_failures_) {  // log the first failure of a series, not every retry
      char a[32];
      std::fprintf(log_, "muitare-canbridge: tcp cannot connect to %s (%s); retrying every %u ms\n",
                   format_address(config_.peer, a, sizeof(a)), why, config_.reconnect_ms);
      std::fflush(log_);
      quiet_failures_ = true;
    }
    close_connection();
    next_attempt_us_ = now_us + TimeUs{config_.reconnect_ms} * 1000;
  }

  void begin_negotiation() {
    state_ = State::kNegotiating;
    decoder_.reset();
    out_begin_ = out_end_ = 0;
    std::memcpy(out_.data(), kTcpHello, kTcpHelloSize);
    out_end_ = kTcpHelloSize;
  }

  void accept_peers(TimeUs now_us) {
    for (int i = 0; i < 16; ++i) {
      sockaddr_in from{};
      socklen_t len = sizeof(from);
      const int fd = ::accept4(listen_fd_, reinterpret_cast<sockaddr*>(&from), &len, SOCK_CLOEXEC | SOCK_NONBLOCK);
      if (fd < 0) return;
      if (!allow_.allows(from.sin_addr)) {
        ++stats_.not_allowed;
        log("refused a connection from (not in the allow-list)", from);
        ::close(fd);
        continue;
      }
      if (fd_ >= 0) {
        log("replacing the connection of", peer_);
        disconnect(now_us, nullptr);
      }
      tune_connection(fd);
      fd_ = fd;
      peer_ = from;
      begin_negotiation();
      write_out(now_us);
    }
  }

  void on_connection(short revents, TimeUs now_us, FrameQueue& to_bus) {
    if (state_ == State::kConnecting) {
      int err = 0;
      socklen_t len = sizeof(err);
      ::getsockopt(fd_, SOL_SOCKET, SO_ERROR, &err, &len);
      if (err != 0) {
        fail_connect(now_us, std::strerror(err));
        return;
      }
      begin_negotiation();
      write_out(now_us);
      return;
    }
    if ((revents & POLLIN) != 0 || (revents & (POLLHUP | POLLERR)) != 0) read_in(now_us, to_bus);
    if (fd_ >= 0 && (revents & POLLOUT) != 0) write_out(now_us);
  }

  void read_in(TimeUs now_us, FrameQueue& to_bus) {
    const ssize_t got = ::recv(fd_, in_.data(), in_.size(), MSG_DONTWAIT);
    if (got == 0) {
      disconnect(now_us, "closed by");
      return;
    }
    if (got < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return;
      disconnect(now_us, "connection failed with");
      return;
    }
    size_t at = 0;
    const size_t size = static_cast<size_t>(got);
    while (at < size) {
      size_t used = 0;
      can::Frame f{};
      const TcpStreamDecoder::Feed r = decoder_.feed(in_.data() + at, size - at, used, f);
      at += used;
      if (state_ == State::kNegotiating && decoder_.hello_done()) {
        state_ = State::kReady;
        ++stats_.connects;
        quiet_failures_ = false;
        log("connected to", peer_);
      }
      if (r == TcpStreamDecoder::Feed::kFrame) {
        ++stats_.net_rx_frames;
        if (!to_bus.push(f, now_us)) ++stats_.dropped_to_bus;
      } else if (r == TcpStreamDecoder::Feed::kError) {
        stats_.count_malformed(decoder_.error());
        char why[64];
        std::snprintf(why, sizeof(why), "dropped (%s) the stream of", to_string(decoder_.error()));
        disconnect(now_us, why);
        return;
      }
    }
  }

  void write_out(TimeUs now_us) {
    while (fd_ >= 0 && out_end_ > out_begin_) {
      const ssize_t n = ::send(fd_, out_.data() + out_begin_, out_end_ - out_begin_, MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n > 0) {
        out_begin_ += static_cast<size_t>(n);
        continue;
      }
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return;
      ++stats_.net_tx_errors;
      disconnect(now_us, "lost (send failed)");
      return;
    }
    if (out_begin_ == out_end_) out_begin_ = out_end_ = 0;
  }

  void compact() {
    if (out_begin_ == 0) return;
    std::memmove(out_.data(), out_.data() + out_begin_, out_end_ - out_begin_);
    out_end_ -= out_begin_;
    out_begin_ = 0;
  }

  void disconnect(TimeUs now_us, const char* why) {
    if (state_ == State::kReady || state_ == State::kNegotiating) ++stats_.disconnects;
    if (why != nullptr) log(why, peer_);
    close_connection();
    next_attempt_us_ = now_us + TimeUs{config_.reconnect_ms} * 1000;
  }

  void close_connection() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    state_ = State::kDisconnected;
    out_begin_ = out_end_ = 0;
    decoder_.reset();
  }

  int listen_fd_;
  int fd_ = -1;
  State state_ = State::kDisconnected;
  BridgeConfig config_;
  BridgeStats& stats_;
  FILE* log_;
  AllowList allow_;
  sockaddr_in peer_{};
  TcpStreamDecoder decoder_;
  std::vector<uint8_t> out_;
  size_t out_begin_ = 0, out_end_ = 0;
  std::vector<uint8_t> in_;
  TimeUs next_attempt_us_ = 0;  // the first attempt at once
  TimeUs connect_deadline_us_ = 0;
  bool quiet_failures_ = false;
};

}  // namespace

std::unique_ptr<NetLink> open_tcp_link(const BridgeConfig& config, BridgeStats& stats, FILE* log,
                                       bus::ErrorText* error) {
  if (config.has_peer == config.has_listen) {
    MUITARE_BUS_ERROR(error, "TCP takes either --peer HOST:PORT (connect) or --listen [ADDR:]PORT (accept)");
    return nullptr;
  }
  int listen_fd = -1;
  if (config.has_listen) {
    listen_fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    const int one = 1;
    ::setsockopt(listen_fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
    if (listen_fd < 0 || ::bind(listen_fd, reinterpret_cast<const sockaddr*>(&config.listen), sizeof(config.listen)) != 0 ||
        ::listen(listen_fd, 4) != 0) {
      char a[32];
      MUITARE_BUS_ERROR(error, "cannot listen on TCP %s: %s", format_address(config.listen, a, sizeof(a)),
                        std::strerror(errno));
      if (listen_fd >= 0) ::close(listen_fd);
      return nullptr;
    }
  }
  return std::make_unique<TcpLink>(listen_fd, config, stats, log);
}

}  // namespace muitare::canbridge
