// Helpers for the bridge tests: the bridge's stats line, a bus client port (loopback ports: loopback.hpp).
#pragma once

#include <arpa/inet.h>
#include <fcntl.h>  // before process.hpp, which uses O_* without including it
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "shared/bus/open_port.hpp"
#include "tests/tools/loopback.hpp"
#include "tests/tools/process.hpp"

namespace muitare::testing {

// The value of `key` in the last "stats ..." line of `text` (-1 when absent).
inline long long stat_value(const std::string& text, const std::string& key) {
  const size_t line = text.rfind(" stats ");
  if (line == std::string::npos) return -1;
  const size_t at = text.find(" " + key + "=", line);
  if (at == std::string::npos) return -1;
  return std::stoll(text.substr(at + key.size() + 2));
}

inline int count_of(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// Asks a running bridge for its statistics (SIGUSR1) and returns its stderr once the new line is there.
inline std::string bridge_stats(const Child& bridge) {
  const int before = count_of(bridge.err(), " stats ");
  bridge.signal(SIGUSR1);
  for (int i = 0; i < 400; ++i) {
    const std::string e = bridge.err();
    if (count_of(e, " stats ") > before) return e;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return bridge.err();
}

inline bool wait_for_text(const Child& c, const std::string& what, int count = 1, int timeout_ms = 5000) {
  for (int i = 0; i < timeout_ms / 5; ++i) {
    if (count_of(c.err(), what) >= count) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

inline std::unique_ptr<bus::PollablePort> open_bus(const std::string& name) {
  bus::ErrorText e;
  return bus::open_os_port("bus:" + name, bus::PortOptions{}, &e);
}

}  // namespace muitare::testing
