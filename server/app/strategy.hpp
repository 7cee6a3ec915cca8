// The exploration strategies a run compares (one flag each), and what each means for merging and planning.
#pragma once

#include <optional>
#include <string>

#include "server/explore/plan_result.hpp"
#include "server/merge/merge_config.hpp"

namespace muitare::server {

enum class Strategy {
  kMuiTare,  // adaptive merging (Alg. 1-2) + cooperative min-max global planner (Alg. 3)
  kMtare,    // adaptive merging, but every agent plans alone (TARE's single-agent TSP per agent)
  kTrust,    // TRUST-Explorer-style merging (fixed trajectory repetition) + cooperative planner
  kSmmr,     // SMMR-style merging (merge on detection) + cooperative planner
  kTare,     // single-agent TARE: no merging, each agent explores its own map alone
};

std::optional<Strategy> parse_strategy(const std::string& name);  // "mui-tare", "mtare", ...
const char* to_string(Strategy s);
// Which merge strategy runs under a strategy (nullopt: no merging at all).
std::optional<merge::MergeStrategy> merge_strategy_of(Strategy s);
explore::PlanMode plan_mode_of(Strategy s);

}  // namespace muitare::server
