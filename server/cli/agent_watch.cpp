#include "server/cli/agent_watch.hpp"

#include <cstdio>

namespace muitare::server::cli {

std::vector<std::string> AgentWatch::update(const AgentRegistry& registry, double server_s, double unix_s) {
  std::vector<std::string> lines;
  char buf[160];
  for (const auto& [id, r] : registry.agents()) {
    if (r.heartbeats == 0) continue;
    const int agent = static_cast<int>(id);
    const auto key = std::make_pair(agent, r.session);
    if (sessions_.count(key) == 0) sessions_[key] = SessionSeen{agent, r.session, unix_s, server_s};
    auto it = last_.find(agent);
    if (it == last_.end()) {
      ++counters_.joined;
      std::snprintf(buf, sizeof(buf), "agent %d joined (session %u)", agent, r.session);
      lines.emplace_back(buf);
      last_[agent] = Last{r.session, r.online};
      continue;
    }
    Last& l = it->second;
    if (r.session != l.session) {
      ++counters_.rebooted;
      std::snprintf(buf, sizeof(buf), "agent %d restarted (session %u -> %u): a new segment", agent, l.session,
                    r.session);
      lines.emplace_back(buf);
    } else if (l.online && !r.online) {
      ++counters_.lost;
      std::snprintf(buf, sizeof(buf), "agent %d lost (no heartbeat for %.1f s)", agent, server_s - r.last_heard_s);
      lines.emplace_back(buf);
    } else if (!l.online && r.online) {
      ++counters_.returned;
      std::snprintf(buf, sizeof(buf), "agent %d back (session %u)", agent, r.session);
      lines.emplace_back(buf);
    }
    l = Last{r.session, r.online};
  }
  return lines;
}

}  // namespace muitare::server::cli
