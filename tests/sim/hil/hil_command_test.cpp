// `muitare-sim hil` as a process on a userspace bus (`muitare-canbus`): a fake agent commands forward
// motion and checks the drive's WheelOdometry (rate, integration) and DriveStatus, and that VLP-16
// packets arrive on its UDP port; hostile frames (malformed commands, other nodes, a flood) are counted
// and survived; SIGINT stops it cleanly with a ground-truth file of the contract's fields; bad flags are
// usage errors.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "firmware/core/drive/drive_odometry.hpp"
#include "shared/bus/open_port.hpp"
#include "shared/protocol/messages.hpp"
#include "tests/tools/process.hpp"

namespace muitare::sim::hil {
namespace {

using muitare::testing::Child;
using muitare::testing::tool;

// A name unique to this test process (parallel ctest runs never share a bus).
std::string unique(const char* what) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "h%d-%s", static_cast<int>(::getpid()), what);
  return buf;
}

// A UDP socket bound on 127.0.0.1:port (0 = any free port), non-blocking.
struct UdpListener {
  explicit UdpListener(uint16_t want) {
    fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(want);
    if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return;
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    port = ntohs(a.sin_port);
  }
  ~UdpListener() { ::close(fd); }
  // Reads every datagram waiting; counts those of the VLP-16's 1206 bytes with the factory bytes.
  void drain() {
    uint8_t buf[2048];
    for (;;) {
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n < 0) return;
      ++datagrams;
      if (n == 1206 && buf[0] == 0xFF && buf[1] == 0xEE && buf[1204] == 0x37 && buf[1205] == 0x22) ++vlp16_packets;
    }
  }
  int fd = -1;
  uint16_t port = 0;
  int datagrams = 0, vlp16_packets = 0;
};

// Two free consecutive UDP ports for two robots' lidars (the sim sends to base and base + 1).
uint16_t free_port_pair() {
  for (int attempt = 0; attempt < 50; ++attempt) {
    UdpListener a(0);
    if (a.port == 0 || a.port == 65535) continue;
    const uint16_t base = a.port;
    ::close(a.fd);
    a.fd = -1;
    UdpListener x(base), y(static_cast<uint16_t>(base + 1));
    if (x.port == base && y.port == base + 1) return base;
  }
  return 0;
}

// The number after the first whole word `name` followed by a space (no std::regex: GCC 12 warns
// maybe-uninitialized inside <regex> at -O2 with the sanitizers, and -Werror makes that fatal).
uint64_t counter(const std::string& text, const std::string& name) {
  const std::string key = name + " ";
  for (size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + 1)) {
    const bool word_start = at == 0 || !(std::isalnum(static_cast<unsigned char>(text[at - 1])) || text[at - 1] == '_');
    const size_t digits = at + key.size();
    if (!word_start || digits >= text.size() || !std::isdigit(static_cast<unsigned char>(text[digits]))) continue;
    return std::stoull(text.substr(digits));
  }
  return UINT64_MAX;
}

class HilProcess : public ::testing::Test {
 protected:
  void SetUp() override {
    bus_name_ = unique("bus");
    bus_ = std::make_unique<Child>(std::vector<std::string>{tool("muitare-canbus"), bus_name_}, bus_name_);
    ASSERT_TRUE(bus_->started());
    ASSERT_TRUE(muitare::testing::wait_bus_sockets(bus_name_, 1)) << "muitare-canbus did not come up";
  }
  void TearDown() override {
    if (bus_) {
      bus_->signal(SIGTERM);
      bus_->wait(3000);
    }
  }
  std::string bus_name_;
  std::unique_ptr<Child> bus_;
};

TEST_F(HilProcess, DrivesOnCommandPublishesOdometryAndLidarAndStopsCleanly) {
  const uint16_t port_base = free_port_pair();
  ASSERT_NE(port_base, 0) << "no two free consecutive UDP ports";
  UdpListener lidar1(port_base), lidar2(static_cast<uint16_t>(port_base + 1));
  ASSERT_EQ(lidar1.port, port_base);
  const std::string gt = "/tmp/muitare-hil-test-" + std::to_string(::getpid()) + "/gt.json";
  Child sim({tool("muitare-sim"), "hil", "rooms", "--bus", "bus:" + bus_name_, "--agents", "2", "--seed", "2",
             "--lidar-port-base", std::to_string(port_base), "--lidar-columns", "360", "--ground-truth", gt, "--progress",
             "off"},
            "hil-sim");
  ASSERT_TRUE(sim.started());

  bus::ErrorText err;
  auto agent = bus::open_os_port("bus:" + bus_name_, bus::PortOptions{}, &err);
  ASSERT_NE(agent, nullptr) << err.c_str();
  // Wait (bounded) until the drive of robot 1 talks: the world is built.
  firmware::DriveOdometry integrator;  // never given an attitude: planar
  can::Frame f;
  int odometry = 0, odometry_moving = 0;
  protocol::DriveStatus status;
  uint16_t last_stamp = 0;
  bool stamps_20ms = true;
  auto read_bus = [&] {
    while (agent->receive(f, nullptr) == can::ReceiveResult::kFrame) {
      const protocol::CanId id = protocol::parse_id(can::raw_id(f));
      if (id.src != protocol::drive_node_of(1) || id.dst != 1) continue;
      protocol::WheelOdometry w;
      if (protocol::decode(f, w) == Status::kOk) {
        if (odometry > 0 && static_cast<uint16_t>(w.stamp_ms - last_stamp) != 20) stamps_20ms = false;
        last_stamp = w.stamp_ms;
        ++odometry;
        integrator.add(w);
        if (w.forward_mps > 0.3f) ++odometry_moving;
      }
      protocol::decode(f, status);
    }
  };
  const auto t0 = std::chrono::steady_clock::now();
  while (odometry == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20)) {
    agent->wait_readable(50);
    read_bus();
  }
  ASSERT_GT(odometry, 0) << "no WheelOdometry from drive 0x41; sim stderr:\n" << sim.err();
  EXPECT_EQ(status.state, protocol::DriveState::kDisabled);

  // 3 s of 50 Hz forward commands, with hostile frames mixed in.
  const int odometry_before = odometry;
  const auto start = std::chrono::steady_clock::now();
  uint16_t seq = 0;
  int hostile = 0;
  for (int tick = 0; tick < 150; ++tick) {
    protocol::VelocityCommand m;
    m.forward_mps = 0.6f;
    m.timeout_ms = 100;
    m.seq = seq++;
    ASSERT_EQ(agent->send(protocol::encode(m, 1, protocol::drive_node_of(1)), bus::monotonic_now_us() + 20000),
              can::SendResult::kSent);
    if (tick % 10 == 5) {
      can::Frame bad = protocol::encode(m, 1, protocol::drive_node_of(1));
      bad.len = 3;  // malformed VelocityCommand
      agent->send(bad, bus::monotonic_now_us() + 20000);
      can::Frame sff{};  // an 11-bit frame
      sff.can_id = 0x123;
      sff.len = 2;
      agent->send(sff, bus::monotonic_now_us() + 20000);
      m.forward_mps = 25.0f;  // a huge speed for robot 2 from an intruder node: rejected
      agent->send(protocol::encode(m, 0x77, protocol::drive_node_of(2)), bus::monotonic_now_us() + 20000);
      hostile += 3;
    }
    std::this_thread::sleep_until(start + std::chrono::milliseconds(20 * (tick + 1)));
    read_bus();
    lidar1.drain();
    lidar2.drain();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // In simulated time the drive publishes exactly every 20 ms with no gap; in wall time that is 50 Hz
  // when the simulator keeps real time (on a machine too loaded for that it says so; the wall rate is
  // then only checked to be in the tens).
  const int published = odometry - odometry_before;
  const double wall_rate = published / seconds;
  EXPECT_TRUE(stamps_20ms) << "drive stamps 20 ms apart, none missing";
  EXPECT_LT(wall_rate, 55.0) << "never faster than real time";
  EXPECT_GT(wall_rate, 1.0);
  std::printf("WheelOdometry %.1f Hz wall clock over %.1f s\n", wall_rate, seconds);
  EXPECT_EQ(status.state, protocol::DriveState::kRunning);
  EXPECT_GT(odometry_moving, published / 2);
  // 0.6 m/s for the simulated time the commands covered (published / 50 s), less the 0.4 s ramp.
  const double expected_m = 0.6 * (published / 50.0 - 0.4);
  const double driven = std::hypot(integrator.planar().x, integrator.planar().y);
  EXPECT_GT(driven, 0.8 * expected_m) << "0.6 m/s";
  EXPECT_LT(driven, 1.2 * expected_m + 0.1);
  EXPECT_GT(lidar1.vlp16_packets, 50) << "VLP-16 packets on robot 1's port";
  EXPECT_GT(lidar2.vlp16_packets, 50) << "and on robot 2's";
  EXPECT_EQ(lidar1.datagrams, lidar1.vlp16_packets) << "nothing but VLP-16 data packets";

  // A flood from an unknown node: the simulator keeps real time (or says it cannot).
  can::Frame junk = protocol::encode(protocol::Heartbeat{}, 0x66, 0x55);
  int flooded = 0;
  for (int i = 0; i < 20000; ++i)
    if (agent->send(junk, 0) == can::SendResult::kSent) ++flooded;
  // The agent goes quiet: the drive times out.
  const auto quiet = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - quiet < std::chrono::milliseconds(600)) {
    agent->wait_readable(20);
    read_bus();
  }
  EXPECT_EQ(status.state, protocol::DriveState::kCommandTimeout);

  sim.signal(SIGINT);
  ASSERT_EQ(sim.wait(15000), 0) << sim.err();
  const std::string out = sim.out();
  EXPECT_GE(counter(out, "malformed"), 15u) << out;
  EXPECT_GE(counter(out, "rejected"), 15u) << out;
  EXPECT_GE(counter(out, "not_protocol"), 15u) << out;
  EXPECT_GE(counter(out, "timeouts"), 1u) << out;
  EXPECT_GE(counter(out, "other_traffic"), static_cast<uint64_t>(flooded) / 2) << out;
  EXPECT_EQ(counter(out, "clamped"), 0u) << "the intruder's huge speed never reached a drive";
  // 360 columns at 10 Hz is 150 packets per simulated second per robot.
  double sim_s = 0;
  ASSERT_EQ(std::sscanf(out.c_str(), "hil sim_s %lf", &sim_s), 1) << out;
  EXPECT_NEAR(static_cast<double>(counter(out, "packets_sent")), 2 * 150 * sim_s, 2 * 150 * 0.15) << out;
  EXPECT_EQ(counter(out, "send_errors"), 0u) << out;
  // Slower than real time (a loaded machine, a sanitizer build) only when it said so.
  double factor = 0;
  ASSERT_EQ(std::sscanf(out.c_str(), "hil sim_s %*f wall_s %*f realtime_factor %lf", &factor), 1) << out;
  if (wall_rate < 45.0) {
    EXPECT_LT(factor, 0.95) << "odometry at " << wall_rate << " Hz wall clock, yet the simulator claims real time";
  }
  // (The stderr line "cannot keep real time" comes per 5 s window; this run may end before one does.)

  // The ground truth: the contract's fields; robot 1 moved, robot 2 did not.
  const nlohmann::json j = nlohmann::json::parse(muitare::testing::read_file(gt));
  EXPECT_EQ(j.at("world"), "rooms");
  EXPECT_EQ(j.at("clock"), "unix");
  EXPECT_GT(j.at("explorable_volume_m3").get<double>(), 100.0);
  const auto& timeline = j.at("timeline");
  EXPECT_NEAR(static_cast<double>(timeline.size()), sim_s + 1, 2) << "1 Hz of simulated time, and one at the end";
  const double now_unix = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  for (size_t i = 0; i < timeline.size(); ++i) {
    EXPECT_LT(std::abs(timeline[i].at("t_unix_s").get<double>() - now_unix), 120.0);
    EXPECT_LE(timeline[i].at("explored_m3").get<double>(), j["explorable_volume_m3"].get<double>());
    if (i > 0) {
      EXPECT_GE(timeline[i]["t_unix_s"].get<double>(), timeline[i - 1]["t_unix_s"].get<double>());
    }
  }
  ASSERT_EQ(j.at("robots").size(), 2u);
  for (int r = 0; r < 2; ++r) {
    const auto& robot = j["robots"][r];
    EXPECT_EQ(robot.at("node"), r + 1);
    const auto& tr = robot.at("trajectory");
    EXPECT_NEAR(static_cast<double>(tr.size()), 5 * sim_s + 1, 3) << "5 Hz of simulated time";
    ASSERT_GE(tr.size(), 2u);
    for (const char* k : {"t_unix_s", "x", "y", "z", "yaw"}) EXPECT_TRUE(tr[0].contains(k)) << k;
    const double dx = tr.back()["x"].get<double>() - tr.front()["x"].get<double>();
    const double dy = tr.back()["y"].get<double>() - tr.front()["y"].get<double>();
    if (r == 0) {
      EXPECT_GT(std::hypot(dx, dy), 0.7 * expected_m);
    } else {
      EXPECT_LT(std::hypot(dx, dy), 0.2);
    }
  }
  const std::string png = gt.substr(0, gt.find_last_of('/')) + "/trajectories.png";
  EXPECT_EQ(muitare::testing::read_file(png).substr(1, 3), "PNG");
  std::remove(gt.c_str());
  std::remove(png.c_str());
}

// The bus process dies and comes back (same name): the simulator keeps time, its port rejoins, and
// the drive answers a new agent's commands again.
TEST_F(HilProcess, SurvivesABusRestart) {
  Child sim({tool("muitare-sim"), "hil", "rooms", "--bus", "bus:" + bus_name_, "--agents", "1", "--lidar-port-base",
             "0", "--progress", "off"},
            "hil-restart-sim");
  ASSERT_TRUE(sim.started());
  auto heard_drive = [&](int timeout_ms) {
    bus::ErrorText err;
    auto agent = bus::open_os_port("bus:" + bus_name_, bus::PortOptions{}, &err);
    if (!agent) return false;
    const TimeUs end = bus::monotonic_now_us() + static_cast<TimeUs>(timeout_ms) * 1000u;
    can::Frame f;
    while (bus::monotonic_now_us() < end) {
      protocol::VelocityCommand m;
      m.forward_mps = 0.2f;
      m.timeout_ms = 100;
      agent->send(protocol::encode(m, 1, protocol::drive_node_of(1)), 0);
      agent->wait_readable(20);
      while (agent->receive(f, nullptr) == can::ReceiveResult::kFrame) {
        protocol::DriveStatus s;
        if (protocol::decode(f, s) == Status::kOk && s.state == protocol::DriveState::kRunning) return true;
      }
    }
    return false;
  };
  ASSERT_TRUE(heard_drive(20000)) << sim.err();
  bus_->signal(SIGKILL);
  bus_->wait(3000);
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  bus_ = std::make_unique<Child>(std::vector<std::string>{tool("muitare-canbus"), bus_name_}, bus_name_ + "-2");
  ASSERT_TRUE(muitare::testing::wait_bus_sockets(bus_name_, 1));
  EXPECT_TRUE(heard_drive(10000)) << "the drive did not answer after the bus restart; sim stderr:\n" << sim.err();
  sim.signal(SIGTERM);
  EXPECT_EQ(sim.wait(15000), 0) << sim.err();
  EXPECT_GT(counter(sim.out(), "commands"), 0u) << sim.out();
}

TEST(HilFlags, BadFlagsAreUsageErrors) {
  const std::string sim = tool("muitare-sim");
  std::string out, err;
  struct Case {
    std::vector<std::string> args;
    const char* says;
  } cases[] = {
      {{"hil", "rooms"}, "--bus"},
      {{"hil", "--bus", "bus:x"}, "world NAME"},
      {{"hil", "rooms", "--bus", "bus:x", "--agents", "0"}, "--agents"},
      {{"hil", "rooms", "--bus", "bus:x", "--agents", "33"}, "--agents"},
      {{"hil", "rooms", "--bus", "mem:"}, "mem:"},
      {{"hil", "rooms", "--bus", "bus:x", "--lidar-columns", "7"}, "--lidar-columns"},
      {{"hil", "rooms", "--bus", "bus:x", "--lidar-columns", "700"}, "--lidar-columns"},
      {{"hil", "rooms", "--bus", "bus:x", "--progress", "loud"}, "--progress"},
      {{"hil", "rooms", "--bus", "bus:x", "--duration-s", "-1"}, "--duration-s"},
      {{"hil", "rooms", "--bus", "bus:x", "--lidar-port-base", "65535", "--agents", "2"}, "--lidar-port-base"},
      {{"hil", "rooms", "--bus", "bus:x", "--frobnicate", "1"}, "--frobnicate"},
      {{"hil", "nowhere", "--bus", "bus:x"}, "world"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> argv{sim};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    EXPECT_EQ(muitare::testing::run(argv, "hil-flags", &out, &err), 2) << c.args.back() << ": " << err;
    EXPECT_NE(err.find(c.says), std::string::npos) << err;
  }
}

TEST(HilFlags, ABusThatIsNotRunningIsAFailureSaidPlainly) {
  std::string out, err;
  const int rc = muitare::testing::run({tool("muitare-sim"), "hil", "rooms", "--bus", "bus:" + unique("absent"),
                                        "--lidar-port-base", "0", "--duration-s", "1"},
                                       "hil-nobus", &out, &err, 30000);
  EXPECT_EQ(rc, 1) << err;
  EXPECT_NE(err.find("cannot open bus"), std::string::npos) << err;
}

}  // namespace
}  // namespace muitare::sim::hil
