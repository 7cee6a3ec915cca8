#include "server/report/merge_candidates.hpp"

#include <algorithm>
#include <utility>
#include <vector>

namespace muitare::server {

nlohmann::json to_json(const MergeCandidateCounts& counts) {
  nlohmann::json rejected = nlohmann::json::object();
  for (const auto& [reason, n] : counts.rejected) rejected[reason] = n;
  return {{"detected", counts.detected}, {"merged", counts.merged}, {"open", counts.open}, {"rejected", rejected}};
}

std::string describe(const MergeCandidateCounts& counts) {
  std::string out = std::to_string(counts.detected) + (counts.detected == 1 ? " candidate" : " candidates");
  if (counts.detected == 0) return out;
  out += ": " + std::to_string(counts.merged) + " merged";
  if (counts.open > 0) out += ", " + std::to_string(counts.open) + " open";
  std::vector<std::pair<std::string, uint64_t>> reasons(counts.rejected.begin(), counts.rejected.end());
  std::stable_sort(reasons.begin(), reasons.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  for (const auto& [reason, n] : reasons) out += ", " + std::to_string(n) + " " + reason;
  return out;
}

}  // namespace muitare::server
