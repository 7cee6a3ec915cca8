#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "server/report/cloud_io.hpp"
#include "server/report/run_report.hpp"
#include "server/report/stats.hpp"

namespace muitare::server {
namespace {

std::string temp_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("muitare-report-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

TEST(Stats, NearestRankPercentiles) {
  std::vector<double> v;
  for (int i = 1; i <= 100; ++i) v.push_back(i);
  const auto s = summarize(v);
  EXPECT_EQ(s.count, 100u);
  EXPECT_DOUBLE_EQ(s.median, 50);
  EXPECT_DOUBLE_EQ(s.p99, 99);
  EXPECT_DOUBLE_EQ(s.max, 100);
  EXPECT_DOUBLE_EQ(s.mean, 50.5);
  EXPECT_EQ(summarize({}).count, 0u);
}

TEST(RunReport, SummaryHasTheInterfaceKeys) {
  RunReport r;
  r.strategy = "mui-tare";
  r.world = "rooms";
  r.agents = 2;
  r.seed = 7;
  r.explored_volume_m3 = 10;
  r.explorable_volume_m3 = 20;
  MergeRecord m;
  m.agents = {1, 2};
  m.time_s = 12.5;
  m.trans_err_m = 0.05;
  m.rot_err_deg = 0.4;
  r.merges.push_back(m);
  r.timeline.push_back({0, 0, 0, 2, 1, 0});
  r.timeline.push_back({1, 10, 1, 1, 2, 3});
  const std::string dir = temp_dir("summary");
  const auto problems = write_run_report(dir, r);
  EXPECT_TRUE(problems.empty()) << problems.front();
  std::ifstream in(dir + "/summary.json");
  const auto j = nlohmann::json::parse(in);
  for (const char* key : {"strategy", "agents", "seed", "world", "sim_time_s", "wall_time_s", "exploration_time_s",
                          "explored_volume_m3", "explorable_volume_m3", "merges", "wrong_merges",
                          "bandwidth_kBps_per_agent", "bus_load_pct", "plan_local_ms", "plan_global_ms"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_TRUE(j["exploration_time_s"].is_null());
  EXPECT_EQ(j["merges"][0]["agents"], nlohmann::json({1, 2}));
  EXPECT_TRUE(j["plan_local_ms"].contains("median"));
  EXPECT_TRUE(j["plan_local_ms"].contains("p99"));
  EXPECT_DOUBLE_EQ(j["explored_share"].get<double>(), 0.5);
  EXPECT_TRUE(std::filesystem::exists(dir + "/timeline.csv"));
  EXPECT_GT(std::filesystem::file_size(dir + "/explored_volume.png"), 1000u);
}

TEST(RunReport, UnwritableFolderIsReported) {
  RunReport r;
  const auto problems = write_run_report("/proc/muitare-cannot-write-here", r);
  ASSERT_FALSE(problems.empty());
}

// The map formats are proven with PCL's own reader (pcl-tools from Debian).
TEST(CloudIo, PcdReadsWithPclTools) {
  if (std::system("command -v pcl_pcd2ply > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "pcl_pcd2ply not found (make setup installs pcl-tools)";
  std::vector<ColouredPoint> pts;
  for (int i = 0; i < 100; ++i) pts.push_back({Eigen::Vector3f(i * 0.1f, -i * 0.2f, 1.5f), 10, 20, 30});
  const std::string dir = temp_dir("pcd");
  ASSERT_EQ(write_pcd(dir + "/map.pcd", pts), "");
  ASSERT_EQ(write_ply(dir + "/map.ply", pts), "");
  const std::string cmd = "pcl_pcd2ply " + dir + "/map.pcd " + dir + "/back.ply > " + dir + "/log.txt 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream back(dir + "/back.ply");
  std::string header((std::istreambuf_iterator<char>(back)), std::istreambuf_iterator<char>());
  EXPECT_NE(header.find("element vertex 100"), std::string::npos);
}

}  // namespace
}  // namespace muitare::server
