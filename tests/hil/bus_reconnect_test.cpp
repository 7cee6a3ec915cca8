// The userspace bus client rejoins a bus that stopped and came back (the bus process restarted):
// counted, frames flow again, no call blocks or crashes while the bus is away.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include "shared/bus/userspace/bus_server.hpp"
#include "shared/bus/userspace/userspace_port.hpp"

namespace muitare::bus {
namespace {

std::string unique_name(const char* what) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "h%d-%s", static_cast<int>(::getpid()), what);
  return buf;
}

class BusThread {
 public:
  explicit BusThread(const std::string& name) {
    ErrorText e;
    server_ = BusServer::open(name.c_str(), {}, &e);
    EXPECT_NE(server_, nullptr) << e.c_str();
    if (server_) thread_ = std::thread([this] { server_->run(); });
  }
  ~BusThread() {
    if (server_) server_->request_stop();
    if (thread_.joinable()) thread_.join();
  }
  size_t clients() const { return server_ ? server_->client_count() : 0; }

 private:
  std::unique_ptr<BusServer> server_;
  std::thread thread_;
};

can::Frame frame_with(uint32_t id) {
  can::Frame f{};
  f.can_id = id | CAN_EFF_FLAG;
  f.len = 8;
  f.data[0] = 0x5A;
  return f;
}

// Receives until a frame with this id arrives or the time is up (reconnect attempts happen inside).
bool receive_id(UserspaceBusPort& p, uint32_t id, int timeout_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end) {
    can::Frame f;
    if (p.receive(f, nullptr) == can::ReceiveResult::kFrame && (f.can_id & CAN_EFF_MASK) == id) return true;
    p.wait_readable(5);
  }
  return false;
}

TEST(BusReconnect, ClientRejoinsARestartedBus) {
  const std::string name = unique_name("restart");
  std::unique_ptr<UserspaceBusPort> a, b;
  {
    BusThread bus(name);
    ErrorText e;
    a = UserspaceBusPort::open(name.c_str(), {}, &e);
    b = UserspaceBusPort::open(name.c_str(), {}, &e);
    ASSERT_TRUE(a && b);
    for (int i = 0; i < 1000 && bus.clients() != 2; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    ASSERT_EQ(a->send(frame_with(0x100), 0), can::SendResult::kSent);
    EXPECT_TRUE(receive_id(*b, 0x100, 2000));
  }
  // The bus is gone: calls fail without blocking, the port says it is disconnected, poll_fd() is -1.
  can::Frame f;
  EXPECT_EQ(b->receive(f, nullptr), can::ReceiveResult::kError);
  EXPECT_TRUE(b->disconnected());
  EXPECT_EQ(b->poll_fd(), -1);
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 50; ++i) {
    a->send(frame_with(0x101), 0);
    b->receive(f, nullptr);
    b->wait_readable(2);
  }
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(2));
  EXPECT_EQ(a->reconnects(), 0u);
  EXPECT_EQ(b->disconnects(), 1u);

  BusThread again(name);
  // Both rejoin on their own within a few reconnect intervals, and frames flow again.
  bool a_back = false;
  for (int i = 0; i < 200 && !a_back; ++i) {
    a_back = a->send(frame_with(0x102), 0) == can::SendResult::kSent && !b->disconnected();
    b->receive(f, nullptr);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(a_back);
  for (int i = 0; i < 1000 && again.clients() != 2; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_EQ(a->send(frame_with(0x103), 0), can::SendResult::kSent);
  EXPECT_TRUE(receive_id(*b, 0x103, 2000));
  EXPECT_EQ(a->reconnects(), 1u);
  EXPECT_EQ(b->reconnects(), 1u);
  EXPECT_EQ(a->disconnects(), 1u);
}

TEST(BusReconnect, StaysDisconnectedWhileNoBusComesBack) {
  const std::string name = unique_name("never");
  std::unique_ptr<UserspaceBusPort> p;
  {
    BusThread bus(name);
    ErrorText e;
    p = UserspaceBusPort::open(name.c_str(), {}, &e);
    ASSERT_TRUE(p);
  }
  can::Frame f;
  for (int i = 0; i < 30; ++i) {
    EXPECT_NE(p->receive(f, nullptr), can::ReceiveResult::kFrame);
    EXPECT_EQ(p->send(frame_with(0x1), 0), can::SendResult::kError);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(p->disconnected());
  EXPECT_EQ(p->reconnects(), 0u);
  EXPECT_EQ(p->disconnects(), 1u);
}

}  // namespace
}  // namespace muitare::bus
