#include "server/report/gnuplot.hpp"

#include <sys/wait.h>

#include <cstdio>

namespace muitare::server {

std::string gnuplot_quote(const std::string& path) {
  std::string q = "'";
  for (char c : path) {
    if (c == '\'') q += "''";
    else q += c;
  }
  return q + "'";
}

std::string run_gnuplot(const std::string& script) {
  FILE* pipe = popen("gnuplot 2>/dev/null", "w");
  if (pipe == nullptr) return "cannot start gnuplot";
  const size_t written = std::fwrite(script.data(), 1, script.size(), pipe);
  const int status = pclose(pipe);
  if (written != script.size()) return "cannot write to gnuplot";
  if (status == -1 || !WIFEXITED(status)) return "gnuplot did not exit normally";
  if (WEXITSTATUS(status) == 127) return "gnuplot is not installed (make setup installs gnuplot-nox)";
  if (WEXITSTATUS(status) != 0) return "gnuplot failed on the plot script";
  return {};
}

}  // namespace muitare::server
