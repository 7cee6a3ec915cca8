// Follows the server's agent registry from outside (Server consumes the link's events itself): which
// agent sessions were heard and when (on CLOCK_REALTIME, to look their frame A_i up in the ground
// truth), and what changed since the last look (joined, rebooted, lost, returned), as lines to log.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "server/link/agent_registry.hpp"

namespace muitare::server::cli {

struct SessionSeen {
  int agent = 0;
  uint16_t session = 0;
  double first_heard_unix_s = 0;
  double first_heard_server_s = 0;
};

struct AgentWatchCounters {
  uint64_t joined = 0;    // first session of an agent
  uint64_t rebooted = 0;  // a new session of a known agent (restart)
  uint64_t lost = 0;      // went silent past the link's timeout
  uint64_t returned = 0;  // heard again after being lost, same session
};

class AgentWatch {
 public:
  // Compares the registry with the last look; returns one log line per change.
  std::vector<std::string> update(const AgentRegistry& registry, double server_s, double unix_s);

  const std::map<std::pair<int, uint16_t>, SessionSeen>& sessions() const { return sessions_; }
  const AgentWatchCounters& counters() const { return counters_; }

 private:
  struct Last {
    uint16_t session = 0;
    bool online = false;
  };
  std::map<int, Last> last_;
  std::map<std::pair<int, uint16_t>, SessionSeen> sessions_;
  AgentWatchCounters counters_;
};

}  // namespace muitare::server::cli
