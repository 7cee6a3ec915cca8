// muitare-agent's timing line (firmware/linux/timing_line.hpp): the keys tools/vcan-vm/hil reads back, the
// task figures from the core's TaskStats, and a buffer too small for the line (cut, terminated, the wanted
// length returned as snprintf does).
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "firmware/linux/timing_line.hpp"

namespace muitare::firmware::linux_agent {
namespace {

struct SilentPort : can::Port {
  can::PortCounters c;
  can::SendResult send(const can::Frame&, TimeUs) override { return can::SendResult::kSent; }
  can::ReceiveResult receive(can::Frame&, TimeUs*) override { return can::ReceiveResult::kEmpty; }
  const can::PortCounters& counters() const override { return c; }
};

struct StillDrive : Drive {
  void command(float, float) override {}
};

// Ticks 1 ms apart per read: every measured task run takes at least 1 ms (1,000,000 ns).
struct MillisecondTicks : TickSource {
  uint32_t t = 0;
  uint32_t now_ticks() override { return t += 1000000u; }
};

SilentPort g_port;
StillDrive g_drive;
MillisecondTicks g_ticks;
Agent g_agent(g_port, g_drive, &g_ticks);  // large: static, as in muitare-agent

TEST(TimingLine, NamesEveryTaskAndTheProcessCpu) {
  AgentConfig cfg;
  cfg.node_id = 1;
  cfg.session = 7;
  ASSERT_EQ(g_agent.init(cfg, 0), Status::kOk);
  for (TimeUs now = 0; now <= 200000; now += 1000) g_agent.step(now);
  const TaskStats& link = g_agent.task_stats(TaskId::kLink);
  ASSERT_GT(link.count, 0u);
  char line[512];
  const int n = format_timing_line(g_agent, ProcessCpu{1.0, 0.5}, 2.5, line, sizeof line);
  const std::string s = line;
  EXPECT_EQ(n, static_cast<int>(s.size()));
  EXPECT_EQ(s.rfind("muitare-agent: timing link=", 0), 0u) << s;
  for (const char* key : {" control=", " keyframe=", " safety=", " ingest=", "/p99=", "/max=", "/late="})
    EXPECT_NE(s.find(key), std::string::npos) << key << " in " << s;
  EXPECT_NE(s.find(" link=" + std::to_string(link.count) + "/"), std::string::npos) << s;
  EXPECT_GT(link.total_ticks, 0u);  // measured through the tick source, so the line's total is not 0 ms
  EXPECT_EQ(s.find(" link=" + std::to_string(link.count) + "/0ms/"), std::string::npos) << s;
  EXPECT_NE(s.find(" cpu=1.50s (user 1.00) wall=2.5s"), std::string::npos) << s;
  EXPECT_EQ(s.back(), 's');  // no newline: the caller prints it
}

TEST(TimingLine, ASmallBufferIsCutAndTerminated) {
  char full[512];
  const int n = format_timing_line(g_agent, ProcessCpu{}, 0.0, full, sizeof full);
  char small[24];
  std::memset(small, 'x', sizeof small);
  EXPECT_EQ(format_timing_line(g_agent, ProcessCpu{}, 0.0, small, sizeof small), n);
  EXPECT_EQ(std::strlen(small), sizeof small - 1);
  EXPECT_EQ(std::string(small), std::string(full).substr(0, sizeof small - 1));
  EXPECT_EQ(format_timing_line(g_agent, ProcessCpu{}, 0.0, nullptr, 0), 0);
}

}  // namespace
}  // namespace muitare::firmware::linux_agent
