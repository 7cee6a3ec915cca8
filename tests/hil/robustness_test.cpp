// Bad input for the hardware-in-loop processes (issue #8): agents up before the server, the server
// restarted mid-run, an agent killed and restarted, the bus process restarted, a flood of CAN frames
// from an unknown node, garbage UDP on an agent's lidar port. Every process keeps running or
// recovers, logs and counts the event, and exits 0 on SIGINT with its report complete.
// Process-level: the real muitare-canbus, muitare-server and muitare-agent on a userspace bus.
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "shared/bus/userspace/userspace_port.hpp"
#include "shared/protocol/ids.hpp"
#include "tests/tools/process.hpp"

namespace muitare::testing {
namespace {

std::string unique(const std::string& what) { return "hil" + std::to_string(::getpid()) + what; }

// Polls a child's stderr until it contains `text` (bounded).
bool wait_text(const Child& c, const std::string& text, int timeout_ms) {
  for (int i = 0; i < timeout_ms / 20; ++i) {
    if (c.err().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return c.err().find(text) != std::string::npos;
}

class HilProcesses : public ::testing::Test {
 protected:
  void SetUp() override {
    bus_ = unique(::testing::UnitTest::GetInstance()->current_test_info()->name());
    bus_ = bus_.substr(0, 40);
    out_ = "/tmp/muitare-hil-test-" + std::to_string(::getpid());
    std::filesystem::create_directories(out_);
  }
  void TearDown() override { std::filesystem::remove_all(out_); }

  std::unique_ptr<Child> start_bus(const std::string& tag) {
    auto c = std::make_unique<Child>(std::vector<std::string>{tool("muitare-canbus"), bus_, "-s"}, tag);
    EXPECT_TRUE(wait_bus_sockets(bus_, 1)) << c->err();
    return c;
  }
  std::unique_ptr<Child> start_agent(int node, const std::string& tag, std::vector<std::string> extra = {}) {
    std::vector<std::string> argv{tool("muitare-agent"), "--bus", "bus:" + bus_, "--node", std::to_string(node),
                                  "--drive", "none", "--stats-s", "0"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<Child>(argv, tag);
  }
  std::unique_ptr<Child> start_server(const std::string& name) {
    return std::make_unique<Child>(
        std::vector<std::string>{tool("muitare-server"), "--bus", "bus:" + bus_, "--out", out_, "--name", name,
                                 "--progress", "off"},
        "server-" + name);
  }
  nlohmann::json summary(const std::string& name) {
    return nlohmann::json::parse(read_file(out_ + "/" + name + "/summary.json"));
  }
  // SIGINT and a clean exit with the report written.
  void stop_cleanly(Child& c, const char* what) {
    c.signal(SIGINT);
    EXPECT_EQ(c.wait(20000), 0) << what << ": " << c.err();
  }

  std::string bus_, out_;
};

TEST_F(HilProcesses, AgentsBeforeServerAndAnAgentRestarted) {
  auto bus = start_bus("bus");
  auto a1 = start_agent(1, "a1");
  auto a2 = start_agent(2, "a2");
  std::this_thread::sleep_for(std::chrono::milliseconds(700));  // agents heartbeat to nobody for a while
  auto server = start_server("restart");
  ASSERT_TRUE(wait_text(*server, "agent 1 joined", 5000)) << server->err();
  ASSERT_TRUE(wait_text(*server, "agent 2 joined", 5000)) << server->err();
  a2->signal(SIGKILL);  // killed, no goodbye
  a2->wait(2000);
  a2 = start_agent(2, "a2b");  // a new random session: a reboot as the server sees it
  EXPECT_TRUE(wait_text(*server, "agent 2 restarted", 5000)) << server->err();
  EXPECT_EQ(a1->wait(0), -1) << "agent 1 kept running";
  stop_cleanly(*server, "server");
  const auto s = summary("restart");
  EXPECT_EQ(s["agents"], 2);
  EXPECT_EQ(s["extra"]["agent_events"]["joined"], 2);
  EXPECT_EQ(s["extra"]["agent_events"]["restarted"], 1);
  EXPECT_EQ(s["firmware"]["seen_by_server"][1]["sessions"].size(), 2u);
  for (const char* f : {"timeline.csv", "map.ply", "map.pcd", "explored_volume.png"})
    EXPECT_TRUE(std::filesystem::exists(out_ + "/restart/" + f)) << f;
  stop_cleanly(*a1, "agent 1");
  stop_cleanly(*a2, "agent 2");
  stop_cleanly(*bus, "bus");
}

TEST_F(HilProcesses, ServerRestartedMidRun) {
  auto bus = start_bus("bus");
  auto a1 = start_agent(1, "a1");
  auto first = start_server("first");
  ASSERT_TRUE(wait_text(*first, "agent 1 joined", 5000)) << first->err();
  first->signal(SIGKILL);  // a crash: no report from this one
  first->wait(2000);
  auto second = start_server("second");
  EXPECT_TRUE(wait_text(*second, "agent 1 joined", 5000)) << second->err();
  EXPECT_EQ(a1->wait(0), -1) << "the agent outlived the server's crash";
  second->signal(SIGTERM);  // SIGTERM stops it as cleanly as SIGINT
  EXPECT_EQ(second->wait(20000), 0) << second->err();
  EXPECT_EQ(summary("second")["agents"], 1);
  stop_cleanly(*a1, "agent");
  stop_cleanly(*bus, "bus");
}

TEST_F(HilProcesses, BusProcessRestarted) {
  auto bus = start_bus("bus1");
  auto a1 = start_agent(1, "a1");
  auto server = start_server("busrestart");
  ASSERT_TRUE(wait_text(*server, "agent 1 joined", 5000)) << server->err();
  stop_cleanly(*bus, "first bus");
  EXPECT_TRUE(wait_text(*server, "went away", 3000)) << server->err();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  bus = start_bus("bus2");
  EXPECT_TRUE(wait_text(*server, "rejoined", 3000)) << server->err();
  // The agent rejoined too: its heartbeats reach the server again (it was lost or is still online).
  ASSERT_TRUE(wait_bus_sockets(bus_, 3, 3000)) << "listener + server + agent";
  EXPECT_EQ(a1->wait(0), -1);
  EXPECT_EQ(server->wait(0), -1);
  stop_cleanly(*server, "server");
  const auto s = summary("busrestart");
  EXPECT_EQ(s["extra"]["bus_events"]["disconnects"], 1);
  EXPECT_EQ(s["extra"]["bus_events"]["reconnects"], 1);
  stop_cleanly(*a1, "agent");
  stop_cleanly(*bus, "second bus");
}

TEST_F(HilProcesses, FloodFromAnUnknownNode) {
  auto bus = start_bus("bus");
  auto a1 = start_agent(1, "a1");
  auto server = start_server("flood");
  ASSERT_TRUE(wait_text(*server, "agent 1 joined", 5000)) << server->err();
  bus::ErrorText e;
  auto port = bus::UserspaceBusPort::open(bus_.c_str(), {}, &e);
  ASSERT_TRUE(port) << e.c_str();
  // 20,000 frames as fast as the bus takes them: node 0x7E (neither server, agent nor drive) sending
  // every message type to everyone, random payloads, and 11-bit frames that are not in the catalog.
  std::mt19937 rng(8);
  int sent = 0;
  for (int i = 0; i < 20000; ++i) {
    can::Frame f{};
    if (i % 5 == 4) {
      f.can_id = rng() & CAN_SFF_MASK;
      f.len = static_cast<uint8_t>(rng() % 9);
    } else {
      const auto type = static_cast<protocol::MsgType>(rng() & 0xFF);
      f.can_id = protocol::make_id(protocol::Priority::kLowest, 0, type, static_cast<uint8_t>(rng() % 3 == 0 ? 0 : rng()),
                                   0x7E) |
                 CAN_EFF_FLAG;
      f.len = 64;
      f.flags = CANFD_FDF | CANFD_BRS;
    }
    for (uint8_t k = 0; k < f.len; ++k) f.data[k] = static_cast<uint8_t>(rng());
    if (port->send(f, bus::monotonic_now_us() + 2000) == can::SendResult::kSent) ++sent;
  }
  EXPECT_GT(sent, 15000);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  EXPECT_EQ(server->wait(0), -1) << server->err();
  EXPECT_EQ(a1->wait(0), -1) << a1->err();
  stop_cleanly(*server, "server");
  const auto s = summary("flood");
  EXPECT_GT(s["extra"]["frames_unknown_node"].get<int>(), 10000);
  EXPECT_GT(s["extra"]["frames_not_catalog"].get<int>(), 2000);
  EXPECT_EQ(s["agents"], 1) << "the stranger is not an agent";
  stop_cleanly(*a1, "agent");
  stop_cleanly(*bus, "bus");
}

// The agent's VLP-16 port gets garbage: random datagrams of every size, truncated packets, packets of
// the right size with wrong flags. It keeps running and still talks to the server.
TEST_F(HilProcesses, GarbageOnTheLidarPort) {
  std::string usage;
  run({tool("muitare-agent")}, "agent-usage", nullptr, &usage);
  if (usage.find("--lidar") == std::string::npos) GTEST_SKIP() << "this muitare-agent has no --lidar option yet";
  const int port = 30000 + ::getpid() % 20000;
  auto bus = start_bus("bus");
  auto a1 = start_agent(1, "a1", {"--lidar", "vlp16:" + std::to_string(port)});
  auto server = start_server("garbage");
  ASSERT_TRUE(wait_text(*server, "agent 1 joined", 5000)) << server->err() << a1->err();
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<uint16_t>(port));
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::mt19937 rng(16);
  uint8_t buf[1500];
  for (int i = 0; i < 20000; ++i) {
    size_t len = 0;
    switch (i % 4) {
      case 0: len = rng() % sizeof(buf); break;  // any size
      case 1: len = 1206; break;                 // the right size, random content
      case 2: len = 1206 - 1 - rng() % 100; break;
      case 3: len = 1206; break;
    }
    for (size_t k = 0; k < len; ++k) buf[k] = static_cast<uint8_t>(rng());
    if (i % 4 == 3)  // valid block flags, random azimuths and distances
      for (int b = 0; b < 12; ++b) {
        buf[b * 100] = 0xFF;
        buf[b * 100 + 1] = 0xEE;
      }
    ::sendto(fd, buf, len, 0, reinterpret_cast<sockaddr*>(&to), sizeof(to));
    if (i % 500 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::close(fd);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  EXPECT_EQ(a1->wait(0), -1) << a1->err();
  EXPECT_EQ(server->wait(0), -1) << server->err();
  stop_cleanly(*a1, "agent");
  stop_cleanly(*server, "server");
  EXPECT_EQ(summary("garbage")["extra"]["agent_events"]["lost"], 0) << "the agent kept its heartbeat";
  stop_cleanly(*bus, "bus");
}

// The server's own bad input: usage errors (2), no bus (1, saying so), an unwritable report folder (1,
// saying so), a ground-truth file that is missing or malformed (report without it, 0).
TEST_F(HilProcesses, ServerRefusesBadUsageAndSaysWhy) {
  std::string err;
  EXPECT_EQ(run({tool("muitare-server")}, "usage0", nullptr, &err), 2);
  EXPECT_NE(err.find("--bus is required"), std::string::npos) << err;
  EXPECT_EQ(run({tool("muitare-server"), "--bus", "bus:x", "--strategy", "fastest"}, "usage1", nullptr, &err), 2);
  EXPECT_NE(err.find("--strategy"), std::string::npos) << err;
  EXPECT_EQ(run({tool("muitare-server"), "--help"}, "usage2", nullptr, &err), 0);
  EXPECT_EQ(run({tool("muitare-server"), "--bus", "bus:" + bus_ + "none", "--wait-bus-s", "0.3"}, "nobus", nullptr, &err),
            1);
  EXPECT_NE(err.find("no userspace bus"), std::string::npos) << err;
}

// The agent's --safety switch: a bad value is a usage error naming the option; "on" runs, says so, and
// the agent joins the server as without it.
TEST_F(HilProcesses, AgentSafetySwitchIsCheckedAndTakesEffect) {
  std::string err;
  EXPECT_EQ(run({tool("muitare-agent"), "--bus", "bus:x", "--node", "1", "--safety", "maybe"}, "agent-usage-safety",
                nullptr, &err), 2);
  EXPECT_NE(err.find("--safety takes on or off"), std::string::npos) << err;
  EXPECT_EQ(run({tool("muitare-agent"), "--bus", "bus:x", "--node", "1", "--safety"}, "agent-usage-safety2", nullptr,
                &err), 2);
  auto bus = start_bus("bus");
  auto a1 = start_agent(1, "a1", {"--safety", "on"});
  auto server = start_server("safety");
  ASSERT_TRUE(wait_text(*server, "agent 1 joined", 5000)) << server->err() << a1->err();
  EXPECT_NE(a1->err().find("safety on"), std::string::npos) << a1->err();
  stop_cleanly(*a1, "agent");
  stop_cleanly(*server, "server");
  stop_cleanly(*bus, "bus");
}

// The agent's bus port filters what it reads (--can-filter, on by default: frames from the server to it or to
// all, and from its own drive). A flood from a stranger reaches the agent that reads every frame
// (--can-filter off) and not the filtered one; both stay registered and exit cleanly.
TEST_F(HilProcesses, AgentCanFilterIsCheckedAndKeepsStrangersOut) {
  std::string err;
  EXPECT_EQ(run({tool("muitare-agent"), "--bus", "bus:x", "--node", "1", "--can-filter", "maybe"}, "agent-usage-filter",
                nullptr, &err), 2);
  EXPECT_NE(err.find("--can-filter takes on or off"), std::string::npos) << err;
  auto bus = start_bus("bus");
  auto filtered = start_agent(1, "a1", {"--stats-s", "1"});
  auto everything = start_agent(2, "a2", {"--stats-s", "1", "--can-filter", "off"});
  auto server = start_server("filter");
  ASSERT_TRUE(wait_text(*server, "agent 1 joined", 5000)) << server->err() << filtered->err();
  ASSERT_TRUE(wait_text(*server, "agent 2 joined", 5000)) << server->err() << everything->err();
  EXPECT_NE(filtered->err().find("(filtered: server and own drive)"), std::string::npos) << filtered->err();
  EXPECT_NE(everything->err().find("(every frame)"), std::string::npos) << everything->err();
  bus::ErrorText e;
  auto port = bus::UserspaceBusPort::open(bus_.c_str(), {}, &e);
  ASSERT_TRUE(port) << e.c_str();
  // 4,000 frames from node 0x7E to agent 1, agent 2 and everyone (what the filter must tell apart from the
  // server's frames is the source).
  std::mt19937 rng(9);
  int sent = 0;
  const uint8_t dsts[] = {1, 2, protocol::kBroadcast};
  for (int i = 0; i < 4000; ++i) {
    can::Frame f{};
    f.can_id = protocol::make_id(protocol::Priority::kLowest, 0, protocol::MsgType::kControlCommand, dsts[i % 3], 0x7E) |
               CAN_EFF_FLAG;
    f.len = 8;
    for (uint8_t k = 0; k < f.len; ++k) f.data[k] = static_cast<uint8_t>(rng());
    if (port->send(f, bus::monotonic_now_us() + 2000) == can::SendResult::kSent) ++sent;
    if (i % 500 == 499) std::this_thread::sleep_for(std::chrono::milliseconds(20));  // within the bus's queues
  }
  EXPECT_GT(sent, 3500);
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));  // two more stats lines
  // The core's received-frame count (rx= of the last stats line).
  const auto last_rx = [](const std::string& text) {
    const size_t at = text.rfind(" rx=");
    return at == std::string::npos ? -1L : std::strtol(text.c_str() + at + 4, nullptr, 10);
  };
  const long rx_filtered = last_rx(filtered->err()), rx_all = last_rx(everything->err());
  EXPECT_GE(rx_filtered, 1) << "the server's frames still arrive: " << filtered->err();
  EXPECT_LT(rx_filtered, 1000) << filtered->err();
  EXPECT_GT(rx_all, sent / 2) << everything->err();  // the userspace bus may drop for a slow reader (counted there)
  stop_cleanly(*filtered, "filtered agent");
  stop_cleanly(*everything, "unfiltered agent");
  stop_cleanly(*server, "server");
  EXPECT_EQ(summary("filter")["agents"], 2);
  stop_cleanly(*bus, "bus");
}

TEST_F(HilProcesses, UnwritableReportFolderIsAnError) {
  auto bus = start_bus("bus");
  std::string err;
  EXPECT_EQ(run({tool("muitare-server"), "--bus", "bus:" + bus_, "--out", "/proc/muitare", "--name", "r",
                 "--duration-s", "0.5", "--progress", "off"},
                "unwritable", nullptr, &err),
            1);
  EXPECT_NE(err.find("cannot create /proc/muitare/r"), std::string::npos) << err;
  stop_cleanly(*bus, "bus");
}

TEST_F(HilProcesses, GroundTruthFillsTheReportOrIsReportedMissing) {
  auto bus = start_bus("bus");
  auto a1 = start_agent(1, "a1");
  const double now = static_cast<double>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                             std::chrono::system_clock::now().time_since_epoch())
                                             .count()) *
                     1e-3;
  const std::string truth = out_ + "/truth.json";
  {
    nlohmann::json g = {{"world", "rooms"},
                        {"explorable_volume_m3", 200.0},
                        {"clock", "unix"},
                        {"timeline", {{{"t_unix_s", now - 10}, {"explored_m3", 5.0}}, {{"t_unix_s", now}, {"explored_m3", 50.0}}}},
                        {"robots",
                         {{{"node", 1},
                           {"trajectory",
                            {{{"t_unix_s", now - 10}, {"x", 0}, {"y", 0}, {"z", 0}, {"yaw", 0}},
                             {{"t_unix_s", now + 100}, {"x", 3}, {"y", 4}, {"z", 0}, {"yaw", 0}}}}}}}};
    std::ofstream(truth) << g.dump();
  }
  Child with({tool("muitare-server"), "--bus", "bus:" + bus_, "--out", out_, "--name", "truth", "--duration-s", "1.5",
              "--progress", "off", "--ground-truth", truth},
             "server-truth");
  Child without({tool("muitare-server"), "--bus", "bus:" + bus_, "--out", out_, "--name", "notruth", "--duration-s",
                 "1.5", "--progress", "off", "--ground-truth", out_ + "/missing.json", "--ground-truth-wait-s", "0.2"},
                "server-notruth");
  EXPECT_EQ(with.wait(20000), 0) << with.err();
  EXPECT_EQ(without.wait(20000), 0) << without.err();
  const auto s = summary("truth");
  EXPECT_EQ(s["world"], "rooms");
  EXPECT_DOUBLE_EQ(s["explorable_volume_m3"].get<double>(), 200.0);
  EXPECT_DOUBLE_EQ(s["explored_volume_m3"].get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(s["explored_share"].get<double>(), 0.25);
  EXPECT_NEAR(s["distance_per_agent_m"][0].get<double>(), 5.0, 1e-9);
  EXPECT_EQ(s["extra"]["ground_truth"], "read");
  const auto n = summary("notruth");
  EXPECT_TRUE(n["explored_volume_m3"].is_null());
  EXPECT_NE(n["extra"]["ground_truth"].get<std::string>().find("cannot read"), std::string::npos);
  EXPECT_NE(without.err().find("report without ground truth"), std::string::npos) << without.err();
  stop_cleanly(*a1, "agent");
  stop_cleanly(*bus, "bus");
}

}  // namespace
}  // namespace muitare::testing
