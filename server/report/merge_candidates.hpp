// What became of the merge engine's candidate connections, for the run report: a run that merged nothing
// says whether it found no candidate at all or which gate turned its candidates down.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <string>

namespace muitare::server {

struct MergeCandidateCounts {
  uint64_t detected = 0;  // candidate connections found (each counted once, whatever became of it)
  uint64_t merged = 0;
  uint64_t open = 0;      // not decided yet: waiting for an agent, going back to the overlap, verifying
  std::map<std::string, uint64_t> rejected;  // by the engine's reason name ("icp-failed", "contradicted", ...)
};

// {"detected": N, "merged": N, "open": N, "rejected": {"<reason>": N, ...}}
nlohmann::json to_json(const MergeCandidateCounts& counts);

// "69 candidates: 0 merged, 52 icp-failed, 17 contradicted" (reasons by count, most first).
std::string describe(const MergeCandidateCounts& counts);

}  // namespace muitare::server
