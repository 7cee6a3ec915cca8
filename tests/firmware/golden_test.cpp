// Golden vectors: the host run of the scenario reproduces the recorded lines exactly, and (CI) the
// Cortex-M4 image under QEMU does too (firmware/mcu/run; skipped when the ARM tools are missing).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/golden/golden_scenario.hpp"

namespace muitare::firmware {
namespace {

std::string source_dir() {
  const char* s = std::getenv("MUITARE_SOURCE_DIR");
  return s != nullptr ? s : "";
}

std::vector<std::string> g_lines;

TEST(Golden, HostRunMatchesTheRecording) {
  if (source_dir().empty()) GTEST_SKIP() << "MUITARE_SOURCE_DIR not set (run under ctest)";
  std::ifstream in(source_dir() + "/firmware/mcu/golden/expected.txt");
  ASSERT_TRUE(in.good()) << "firmware/mcu/golden/expected.txt missing";
  std::vector<std::string> want;
  for (std::string l; std::getline(in, l);) want.push_back(l);
  static golden::GoldenScenario scenario(nullptr);
  g_lines.clear();
  ASSERT_EQ(scenario.run([](const char* l) { g_lines.emplace_back(l); }, nullptr), Status::kOk);
  ASSERT_EQ(g_lines.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) EXPECT_EQ(g_lines[i], want[i]) << "line " << i + 1;
}

bool have(const char* tool) { return std::system((std::string("command -v ") + tool + " > /dev/null 2>&1").c_str()) == 0; }

TEST(Golden, CortexM4ImageUnderQemuMatchesTheHost) {
  if (source_dir().empty()) GTEST_SKIP() << "MUITARE_SOURCE_DIR not set (run under ctest)";
  for (const char* tool : {"arm-none-eabi-g++", "qemu-system-arm", "ninja"})
    if (!have(tool)) GTEST_SKIP() << tool << " not installed: the MCU golden-vector check did not run";
  const char* b = std::getenv("MUITARE_BUILD_DIR");
  const std::string build = std::string(b != nullptr ? b : "/tmp") + "/firmware-mcu";
  const std::string cmd = source_dir() + "/firmware/mcu/run " + build + " > " + build + ".out 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream out(build + ".out");
  std::stringstream text;
  text << out.rdbuf();
  EXPECT_EQ(rc, 0) << text.str();
}

}  // namespace
}  // namespace muitare::firmware
