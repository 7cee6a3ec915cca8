#include "shared/bus/userspace/bus_server.hpp"

#include <errno.h>
#include <poll.h>
#include <string.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>

#include "shared/bus/frame_check.hpp"
#include "shared/bus/port_options.hpp"
#include "shared/bus/userspace/wire.hpp"

namespace muitare::bus {

struct BusServer::Client {
  int fd = -1;
  bool hello_seen = false;
  bool dead = false;
  can_filter filters[userspace::kMaxHelloFilters] = {};
  uint8_t filter_count = 0;  // none: every frame
  std::deque<can::Frame> queue;  // frames the socket did not take yet, oldest first
  BusClientStats stats;
};

namespace {
constexpr int kReadBatch = 64;  // packets read from one client before the next one gets a turn
}

BusServer::BusServer(int listen_fd, int wake_fd, const BusServerConfig& config)
    : listen_fd_(listen_fd), wake_fd_(wake_fd), config_(config) {}

BusServer::~BusServer() {
  for (auto& c : clients_) ::close(c->fd);
  ::close(listen_fd_);
  ::close(wake_fd_);
}

std::unique_ptr<BusServer> BusServer::open(const char* name, const BusServerConfig& config, ErrorText* error) {
  const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    MUITARE_BUS_ERROR(error, "bus:%s: socket(AF_UNIX, SOCK_SEQPACKET) failed: %s", name, strerror(errno));
    return nullptr;
  }
  sockaddr_un addr{};
  const socklen_t len = userspace::make_socket_address(name, addr);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), len) != 0) {
    const int e = errno;
    if (e == EADDRINUSE) {
      MUITARE_BUS_ERROR(error, "bus:%s: a bus of that name is already running", name);
    } else {
      MUITARE_BUS_ERROR(error, "bus:%s: bind failed: %s", name, strerror(e));
    }
    ::close(fd);
    return nullptr;
  }
  if (::listen(fd, 64) != 0) {
    MUITARE_BUS_ERROR(error, "bus:%s: listen failed: %s", name, strerror(errno));
    ::close(fd);
    return nullptr;
  }
  const int wake = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake < 0) {
    MUITARE_BUS_ERROR(error, "bus:%s: eventfd failed: %s", name, strerror(errno));
    ::close(fd);
    return nullptr;
  }
  return std::unique_ptr<BusServer>(new BusServer(fd, wake, config));
}

void BusServer::request_stop() {
  stop_.store(true, std::memory_order_relaxed);
  const uint64_t one = 1;
  [[maybe_unused]] ssize_t n = ::write(wake_fd_, &one, sizeof(one));
}

Status BusServer::run() {
  while (!stop_requested()) {
    const Status s = run_once(1000);
    if (s != Status::kOk) return s;
  }
  return Status::kOk;
}

Status BusServer::run_once(int timeout_ms) {
  std::vector<pollfd> fds;
  fds.reserve(clients_.size() + 2);
  fds.push_back({listen_fd_, POLLIN, 0});
  fds.push_back({wake_fd_, POLLIN, 0});
  for (auto& c : clients_) {
    fds.push_back({c->fd, static_cast<short>(POLLIN | (c->queue.empty() ? 0 : POLLOUT)), 0});
  }
  const int n = ::poll(fds.data(), fds.size(), timeout_ms);
  if (n < 0) return errno == EINTR ? Status::kOk : Status::kIoError;
  if (n == 0) return Status::kOk;
  if ((fds[0].revents & (POLLERR | POLLNVAL)) != 0) return Status::kIoError;
  if ((fds[1].revents & POLLIN) != 0) {
    uint64_t count = 0;
    [[maybe_unused]] ssize_t r = ::read(wake_fd_, &count, sizeof(count));
  }
  // Clients in poll order; clients accepted below join the next round.
  const size_t polled = clients_.size();
  for (size_t i = 0; i < polled; ++i) {
    Client& c = *clients_[i];
    const short ev = fds[i + 2].revents;
    if (c.dead) continue;
    if ((ev & POLLIN) != 0) read_client(c);
    if ((ev & (POLLHUP | POLLERR | POLLNVAL)) != 0 && (ev & POLLIN) == 0) c.dead = true;
  }
  // Everything read this round goes out now, in order, to every client that has room.
  for (auto& c : clients_)
    if (!c->dead && !c->queue.empty()) flush(*c);
  if ((fds[0].revents & POLLIN) != 0) accept_clients();
  remove_dead_clients();
  return Status::kOk;
}

void BusServer::accept_clients() {
  for (;;) {
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) return;  // EAGAIN: none left; other errors concern only that connection attempt
    if (clients_.size() >= config_.max_clients) {
      ++stats_.clients_refused;
      ::close(fd);
      continue;
    }
    auto c = std::make_unique<Client>();
    c->fd = fd;
    c->stats.id = next_client_id_++;
    clients_.push_back(std::move(c));
    ++stats_.clients_joined;
    client_count_.store(clients_.size(), std::memory_order_relaxed);
  }
}

void BusServer::read_client(Client& c) {
  // One recvmmsg() takes up to kReadBatch packets: a system call per batch, not per frame.
  // Room for the largest valid packet and more, so an oversized one shows as MSG_TRUNC.
  struct Packet {
    alignas(8) unsigned char bytes[(sizeof(can::Frame) > sizeof(userspace::HelloPacket) ? sizeof(can::Frame)
                                                                                        : sizeof(userspace::HelloPacket)) + 8];
  };
  Packet packets[kReadBatch];
  iovec iov[kReadBatch];
  mmsghdr msgs[kReadBatch];
  std::memset(msgs, 0, sizeof(msgs));
  for (int i = 0; i < kReadBatch; ++i) {
    iov[i] = {packets[i].bytes, sizeof(packets[i].bytes)};
    msgs[i].msg_hdr.msg_iov = &iov[i];
    msgs[i].msg_hdr.msg_iovlen = 1;
  }
  const int got = ::recvmmsg(c.fd, msgs, kReadBatch, MSG_DONTWAIT, nullptr);
  if (got < 0) {
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) c.dead = true;
    return;
  }
  for (int i = 0; i < got && !c.dead; ++i) {
    const unsigned char* buf = packets[i].bytes;
    const size_t n = msgs[i].msg_len;
    const bool truncated = (msgs[i].msg_hdr.msg_flags & MSG_TRUNC) != 0;
    if (n == 0) {  // end of connection (a zero-length SEQPACKET reads the same way)
      c.dead = true;
      return;
    }
    if (!c.hello_seen && n >= sizeof(userspace::Hello) && !truncated) {
      // (No valid frame reads as a hello: the magic as a CAN id is an 11-bit RTR id over 0x7FF.)
      userspace::Hello hello;
      std::memcpy(&hello, buf, sizeof(hello));
      if (hello.magic == userspace::kHelloMagic && hello.version == userspace::kWireVersion &&
          hello.filter_count <= userspace::kMaxHelloFilters && n == userspace::hello_size(hello.filter_count)) {
        c.hello_seen = true;
        c.stats.receive_own = (hello.flags & userspace::kHelloReceiveOwn) != 0;
        c.filter_count = hello.filter_count;
        std::memcpy(c.filters, buf + sizeof(hello), n - sizeof(hello));
        continue;
      }
    }
    c.hello_seen = true;  // a client that starts with a frame gets the defaults (no echo)
    can::Frame frame;
    if (n != sizeof(frame) || truncated) {
      ++c.stats.malformed;
      ++stats_.malformed;
      continue;
    }
    std::memcpy(&frame, buf, sizeof(frame));
    if (!frame_is_valid(frame)) {
      ++c.stats.malformed;
      ++stats_.malformed;
      continue;
    }
    // Bytes past len are not part of the frame; zero them so no client sees another's garbage.
    if (frame.len < sizeof(frame.data)) std::memset(frame.data + frame.len, 0, sizeof(frame.data) - frame.len);
    frame.__res0 = 0;
    frame.__res1 = 0;
    ++c.stats.frames_in;
    ++stats_.frames;
    broadcast(frame, c);
  }
}

void BusServer::broadcast(const can::Frame& frame, const Client& from) {
  for (auto& c : clients_) {
    if (c->dead) continue;
    if (c.get() == &from && !c->stats.receive_own) continue;
    deliver(*c, frame);
  }
}

void BusServer::deliver(Client& c, const can::Frame& frame) {
  // Queued now, written by flush() at the end of the round (one sendmmsg() per client and batch).
  if (!filters_accept(c.filters, c.filter_count, frame.can_id)) {
    ++c.stats.filtered;
    return;
  }
  if (c.queue.size() >= config_.client_queue_frames) {
    ++c.stats.discarded;
    ++stats_.discarded;
    return;
  }
  c.queue.push_back(frame);
}

void BusServer::flush(Client& c) {
  constexpr size_t kBatch = 64;
  while (!c.queue.empty() && !c.dead) {
    const size_t n = c.queue.size() < kBatch ? c.queue.size() : kBatch;
    iovec iov[kBatch];
    mmsghdr msgs[kBatch];
    std::memset(msgs, 0, sizeof(mmsghdr) * n);
    for (size_t i = 0; i < n; ++i) {
      iov[i] = {&c.queue[i], sizeof(can::Frame)};
      msgs[i].msg_hdr.msg_iov = &iov[i];
      msgs[i].msg_hdr.msg_iovlen = 1;
    }
    const int sent = ::sendmmsg(c.fd, msgs, static_cast<unsigned>(n), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (sent < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) c.dead = true;
      return;  // full: POLLOUT brings us back
    }
    c.queue.erase(c.queue.begin(), c.queue.begin() + sent);
    c.stats.frames_out += static_cast<uint64_t>(sent);
    stats_.deliveries += static_cast<uint64_t>(sent);
    if (static_cast<size_t>(sent) < n) return;
  }
}

void BusServer::remove_dead_clients() {
  size_t kept = 0;
  for (size_t i = 0; i < clients_.size(); ++i) {
    if (clients_[i]->dead) {
      ::close(clients_[i]->fd);
      departed_.push_back(clients_[i]->stats);
      ++stats_.clients_left;
    } else {
      clients_[kept++] = std::move(clients_[i]);
    }
  }
  clients_.resize(kept);
  client_count_.store(clients_.size(), std::memory_order_relaxed);
}

std::vector<BusClientStats> BusServer::client_stats() const {
  std::vector<BusClientStats> all = departed_;
  for (const auto& c : clients_) {
    all.push_back(c->stats);
    all.back().queued = c->queue.size();
  }
  return all;
}

}  // namespace muitare::bus
