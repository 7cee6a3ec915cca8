// Running the tools as child processes from a test: spawn with stdout/stderr to files, wait with a
// timeout, read what they printed. Test-only helper.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace muitare::testing {

inline std::string env_or(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && v[0] != '\0' ? v : fallback;
}
// The tools sit beside this test program in BUILD/bin, so the build tree is found from /proc/self/exe
// (MUITARE_BUILD_DIR, when set, wins).
inline std::string build_dir() {
  const char* v = std::getenv("MUITARE_BUILD_DIR");
  if (v != nullptr && v[0] != '\0') return v;
  char exe[4096];
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof(exe) - 1);
  if (n <= 0) return "build";
  std::string path(exe, static_cast<size_t>(n));
  path = path.substr(0, path.find_last_of('/'));  // BUILD/bin
  return path.substr(0, path.find_last_of('/'));  // BUILD
}
inline std::string source_dir() { return env_or("MUITARE_SOURCE_DIR", "."); }
inline std::string tool(const char* name) { return build_dir() + "/bin/" + name; }

inline std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class Child {
 public:
  // argv[0] is the program path. stdout and stderr go to files under /tmp named after `tag`.
  Child(const std::vector<std::string>& argv, const std::string& tag) {
    out_path_ = "/tmp/muitare-test-" + std::to_string(::getpid()) + "-" + tag + ".out";
    err_path_ = "/tmp/muitare-test-" + std::to_string(::getpid()) + "-" + tag + ".err";
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, out_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, err_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    if (posix_spawn(&pid_, args[0], &fa, nullptr, args.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  ~Child() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      int st;
      ::waitpid(pid_, &st, 0);
    }
    std::remove(out_path_.c_str());
    std::remove(err_path_.c_str());
  }
  bool started() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }
  // The exit status, or -1 on timeout (the child keeps running), -2 when killed by a signal.
  int wait(int timeout_ms) {
    if (exited_) return status_;
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      int st = 0;
      const pid_t r = ::waitpid(pid_, &st, WNOHANG);
      if (r == pid_) {
        exited_ = true;
        status_ = WIFEXITED(st) ? WEXITSTATUS(st) : -2;
        return status_;
      }
      if (std::chrono::steady_clock::now() >= end) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  void signal(int sig) const { ::kill(pid_, sig); }
  std::string out() const { return read_file(out_path_); }
  std::string err() const { return read_file(err_path_); }
  const std::string& out_path() const { return out_path_; }

 private:
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = 0;
  std::string out_path_, err_path_;
};

// Runs to completion (bounded) and returns the exit status (-1 on timeout).
inline int run(const std::vector<std::string>& argv, const std::string& tag, std::string* out = nullptr,
               std::string* err = nullptr, int timeout_ms = 10000) {
  Child c(argv, tag);
  if (!c.started()) return -3;
  const int rc = c.wait(timeout_ms);
  if (out) *out = c.out();
  if (err) *err = c.err();
  return rc;
}

// Sockets bound or accepted under the userspace bus's abstract name (1 = the listener only).
inline int bus_socket_count(const std::string& name) {
  std::ifstream in("/proc/net/unix");
  std::string line;
  int n = 0;
  const std::string suffix = " @muitare-canbus/" + name;
  while (std::getline(in, line))
    if (line.size() >= suffix.size() && line.compare(line.size() - suffix.size(), suffix.size(), suffix) == 0) ++n;
  return n;
}

inline bool wait_bus_sockets(const std::string& name, int at_least, int timeout_ms = 5000) {
  for (int i = 0; i < timeout_ms / 5; ++i) {
    if (bus_socket_count(name) >= at_least) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

}  // namespace muitare::testing
