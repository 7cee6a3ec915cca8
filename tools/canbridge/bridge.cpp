#include "tools/canbridge/bridge.hpp"

#include <errno.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <cstring>

#include "shared/bus/open_port.hpp"

namespace muitare::canbridge {
namespace {
constexpr size_t kBusReadsPerRound = 1024;  // bounded so the network side is served under a flood
}

std::unique_ptr<Bridge> Bridge::open(const BridgeConfig& config, FILE* log, bus::ErrorText* error) {
  bus::PortOptions options;  // no own echo: a frame the bridge writes must not travel back
  std::unique_ptr<bus::PollablePort> port = bus::open_os_port(config.bus, options, error);
  if (port == nullptr) return nullptr;
  const int wake = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  if (wake < 0) {
    MUITARE_BUS_ERROR(error, "eventfd(): %s", std::strerror(errno));
    return nullptr;
  }
  std::unique_ptr<Bridge> b(new Bridge(config, log, std::move(port), wake));
  b->link_ = config.transport == Transport::kUdp ? open_udp_link(config, b->stats_, error)
                                                 : open_tcp_link(config, b->stats_, log, error);
  if (b->link_ == nullptr) return nullptr;
  return b;
}

Bridge::Bridge(const BridgeConfig& config, FILE* log, std::unique_ptr<bus::PollablePort> port, int wake_fd)
    : config_(config), log_(log), port_(std::move(port)), wake_fd_(wake_fd), to_net_(config.queue_frames),
      to_bus_(config.queue_frames) {
  if (config_.stats_period_ms > 0) next_stats_us_ = bus::monotonic_now_us() + TimeUs{config_.stats_period_ms} * 1000;
}

Bridge::~Bridge() { ::close(wake_fd_); }

void Bridge::request_stop() {
  stop_.store(true, std::memory_order_relaxed);
  const uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof(one));
}

void Bridge::request_stats() {
  stats_wanted_.store(true, std::memory_order_relaxed);
  const uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof(one));
}

void Bridge::print_stats() {
  char line[1024];
  format_stats(stats_, line, sizeof(line));
  std::fprintf(log_, "muitare-canbridge: %s\n", line);
  std::fflush(log_);
}

void Bridge::read_bus(TimeUs now_us) {
  for (size_t i = 0; i < kBusReadsPerRound; ++i) {
    can::Frame f{};
    const can::ReceiveResult r = port_->receive(f, nullptr);
    if (r != can::ReceiveResult::kFrame) return;
    ++stats_.bus_rx_frames;
    if (!to_net_.push(f, now_us)) ++stats_.dropped_to_net;
  }
}

void Bridge::write_bus() {
  while (!to_bus_.empty()) {
    // Deadline "now": try once. A full bus queue keeps the frame for the next round (the loop then
    // polls with a short timeout); the network queue behind it is bounded and counts what overflows.
    const can::SendResult r = port_->send(to_bus_.front().frame, 0);
    if (r == can::SendResult::kNoSpace) return;
    if (r == can::SendResult::kSent) ++stats_.bus_tx_frames;
    else ++stats_.bus_tx_errors;
    to_bus_.pop();
  }
}

void Bridge::run_once(int timeout_ms) {
  TimeUs now = bus::monotonic_now_us();
  // Wait no longer than the link's next deadline, the next stats line, or 1 ms when the bus was full.
  TimeUs deadline = link_->next_deadline(to_net_);
  if (next_stats_us_ != 0 && next_stats_us_ < deadline) deadline = next_stats_us_;
  int wait_ms = timeout_ms;
  if (deadline != kNever) {
    const TimeUs left = deadline > now ? deadline - now : 0;
    const int left_ms = static_cast<int>((left + 999) / 1000);
    if (wait_ms < 0 || left_ms < wait_ms) wait_ms = left_ms;
  }
  if (!to_bus_.empty() && (wait_ms < 0 || wait_ms > 1)) wait_ms = 1;
  // A userspace bus port whose bus went away has no descriptor (-1, which poll ignores) and rejoins
  // the restarted bus when called: come back for it.
  if (port_->poll_fd() < 0 && (wait_ms < 0 || wait_ms > 100)) wait_ms = 100;

  pollfd fds[2 + kMaxLinkFds];
  fds[0] = pollfd{wake_fd_, POLLIN, 0};
  fds[1] = pollfd{port_->poll_fd(), POLLIN, 0};
  const size_t link_n = link_->poll_fds(fds + 2);
  const int rc = ::poll(fds, 2 + link_n, wait_ms);
  now = bus::monotonic_now_us();
  if (rc > 0 && (fds[0].revents & POLLIN) != 0) {
    uint64_t v;
    [[maybe_unused]] const ssize_t n = ::read(wake_fd_, &v, sizeof(v));
  }
  read_bus(now);  // always: the bus port may hold read-ahead frames its descriptor no longer shows
  if (rc > 0) link_->on_ready(fds + 2, link_n, now, to_bus_);
  link_->tick(now);
  write_bus();
  link_->flush(to_net_, now, false);
  if (stats_wanted_.exchange(false, std::memory_order_relaxed)) print_stats();
  if (next_stats_us_ != 0 && now >= next_stats_us_) {
    print_stats();
    next_stats_us_ = now + TimeUs{config_.stats_period_ms} * 1000;
  }
}

void Bridge::run() {
  while (!stop_requested()) run_once(-1);
  // Last round: what the bus still holds and what is queued goes out.
  const TimeUs now = bus::monotonic_now_us();
  read_bus(now);
  write_bus();
  link_->flush(to_net_, now, true);
}

}  // namespace muitare::canbridge
