// A fresh output folder for one test run: in the temp directory, named by the test and the process (so
// parallel ctest processes do not share it), emptied first.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

namespace muitare::sim {

inline std::string fresh_run_dir(const std::string& prefix, const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / (prefix + "-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir.string();
}

}  // namespace muitare::sim
