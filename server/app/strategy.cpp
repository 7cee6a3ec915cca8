#include "server/app/strategy.hpp"

namespace muitare::server {

std::optional<Strategy> parse_strategy(const std::string& name) {
  if (name == "mui-tare") return Strategy::kMuiTare;
  if (name == "mtare") return Strategy::kMtare;
  if (name == "trust") return Strategy::kTrust;
  if (name == "smmr") return Strategy::kSmmr;
  if (name == "tare") return Strategy::kTare;
  return std::nullopt;
}

const char* to_string(Strategy s) {
  switch (s) {
    case Strategy::kMuiTare: return "mui-tare";
    case Strategy::kMtare: return "mtare";
    case Strategy::kTrust: return "trust";
    case Strategy::kSmmr: return "smmr";
    case Strategy::kTare: return "tare";
  }
  return "?";
}

std::optional<merge::MergeStrategy> merge_strategy_of(Strategy s) {
  switch (s) {
    case Strategy::kMuiTare:
    case Strategy::kMtare: return merge::MergeStrategy::kMuiTare;
    case Strategy::kTrust: return merge::MergeStrategy::kTrust;
    case Strategy::kSmmr: return merge::MergeStrategy::kSmmr;
    case Strategy::kTare: return std::nullopt;
  }
  return std::nullopt;
}

explore::PlanMode plan_mode_of(Strategy s) {
  return (s == Strategy::kMtare || s == Strategy::kTare) ? explore::PlanMode::kIndependent
                                                         : explore::PlanMode::kCooperative;
}

}  // namespace muitare::server
