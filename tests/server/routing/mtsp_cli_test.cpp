// muitare-mtsp end to end: JSON shape, tours in the benchmark convention, costs recomputed from the
// coordinates, flag validation and malformed files (clear error, no crash).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "server/routing/tsplib/tsplib.hpp"
#include "tests/server/routing/reference_data.hpp"

namespace {

struct CliRun {
  int exit_code = -1;
  std::string out;
};

std::string binary() {
  if (const char* build = std::getenv("MUITARE_BUILD_DIR"); build && *build) {
    return std::string(build) + "/bin/muitare-mtsp";
  }
  return MUITARE_MTSP_BINARY;
}

CliRun run(const std::string& args) {
  CliRun r;
  const std::string cmd = binary() + " " + args + " 2>/dev/null";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  size_t got;
  while ((got = fread(buf, 1, sizeof buf, pipe)) > 0) r.out.append(buf, got);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string instance_path(const std::string& name) {
  const std::string data = muitare::routing::testing::reference_data_dir();
  if (data.empty()) return {};
  const auto p = std::filesystem::path(data) / "mtsp" / "instances" / (name + ".tsp");
  return std::filesystem::exists(p) ? p.string() : std::string();
}

std::string write_temp(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / ("muitare_mtsp_test_" + name + ".tsp");
  std::ofstream(p) << text;
  return p.string();
}

class MtspCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(binary())) GTEST_SKIP() << binary() << " not built";
  }
};

TEST_F(MtspCli, SolvesEil51InTheBenchmarkConvention) {
  const std::string path = instance_path("eil51");
  if (path.empty()) GTEST_SKIP() << "MUITARE_REFERENCE_DATA/mtsp/instances/eil51.tsp not available";
  const CliRun r = run(path + " --m 5 --time-limit-ms 100 --seed 3");
  ASSERT_EQ(r.exit_code, 0);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("minmax") && j.contains("total") && j.contains("tours") && j.contains("ms"));
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  const auto inst = muitare::routing::tsplib::parse(ss.str()).instance;
  const auto d = muitare::routing::tsplib::euclidean_matrix(inst);
  const int n = static_cast<int>(inst.x.size());
  ASSERT_EQ(j["tours"].size(), 5u);
  std::vector<int> seen(n + 1, 0);
  double longest = 0;
  double total = 0;
  for (const auto& tour : j["tours"]) {
    ASSERT_GE(tour.size(), 3u);  // every salesman visits at least one node
    EXPECT_EQ(tour.front().get<int>(), 1);
    EXPECT_EQ(tour.back().get<int>(), 1);
    double len = 0;
    for (size_t i = 0; i + 1 < tour.size(); ++i) {
      const int a = tour[i].get<int>();
      const int b = tour[i + 1].get<int>();
      ASSERT_GE(a, 1);
      ASSERT_LE(a, n);
      if (i > 0) ++seen[a];
      len += d[(a - 1) * n + (b - 1)];
    }
    longest = std::max(longest, len);
    total += len;
  }
  for (int v = 2; v <= n; ++v) EXPECT_EQ(seen[v], 1) << "node " << v;
  EXPECT_EQ(seen[1], 0);
  EXPECT_NEAR(j["minmax"].get<double>(), longest, 1e-6);
  EXPECT_NEAR(j["total"].get<double>(), total, 1e-6);
  // Best known (LKH-3) is 118.135: below it is an accounting bug, far above it a broken search.
  EXPECT_GE(longest, 118.135 - 1e-2);
  EXPECT_LE(longest, 118.135 * 1.10);
}

TEST_F(MtspCli, SameSeedAndIterationBudgetGiveTheSameJsonTours) {
  const std::string path = write_temp("det",
                                      "NAME : det\nTYPE : TSP\nDIMENSION : 30\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n" +
                                          [] {
                                            std::string s;
                                            for (int i = 1; i <= 30; ++i) {
                                              s += std::to_string(i) + " " + std::to_string((i * 37) % 101) + " " +
                                                   std::to_string((i * 53) % 97) + "\n";
                                            }
                                            return s;
                                          }());
  const CliRun a = run(path + " --m 3 --time-limit-ms 60000 --max-iterations 100 --seed 9");
  const CliRun b = run(path + " --m 3 --time-limit-ms 60000 --max-iterations 100 --seed 9");
  ASSERT_EQ(a.exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(a.out)["tours"], nlohmann::json::parse(b.out)["tours"]);
}

TEST_F(MtspCli, RejectsBadFlagsWithUsageExitCode) {
  const std::string path = write_temp("flags",
                                      "TYPE : TSP\nDIMENSION : 4\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n"
                                      "1 0 0\n2 1 0\n3 0 1\n4 1 1\nEOF\n");
  for (const std::string& args : {std::string(), path, path + " --m", path + " --m 0", path + " --m -2", path + " --m x",
                                 path + " --m 4", path + " --m 2 --time-limit-ms -5",
                                 path + " --m 2 --time-limit-ms 1e3", path + " --m 2 --seed -1",
                                 path + " --m 2 --bogus", path + " " + path + " --m 2"}) {
    const CliRun r = run(args);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_TRUE(r.out.empty()) << args;
  }
  const CliRun ok = run(path + " --m 3 --time-limit-ms 10");
  EXPECT_EQ(ok.exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(ok.out)["tours"].size(), 3u);
}

TEST_F(MtspCli, MalformedOrMissingFilesFailCleanly) {
  EXPECT_EQ(run("/nonexistent/file.tsp --m 2").exit_code, 1);
  const std::vector<std::string> bad = {
      "", "TYPE : TSP\nDIMENSION : 3\n", "TYPE : TSP\nDIMENSION : 3\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n1 0 0\n",
      std::string("\x7f" "ELF\0\0\0garbage", 14),
      "TYPE : TSP\nDIMENSION : 3\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n1 0 0\n2 nan 0\n3 1 1\n"};
  for (size_t i = 0; i < bad.size(); ++i) {
    const CliRun r = run(write_temp("bad" + std::to_string(i), bad[i]) + " --m 2");
    EXPECT_EQ(r.exit_code, 1) << "file " << i;
    EXPECT_TRUE(r.out.empty());
  }
}

}  // namespace
