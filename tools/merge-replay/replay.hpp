// Offline replay of a candump log (can-utils `candump -l` format) through the server's link (ISO-TP
// reassembly, keyframe chunks) and the merge engine. Agent poses: the latest OdometryPose each agent
// reported, else the pose of its latest keyframe.
#pragma once

#include <istream>
#include <vector>

#include "server/merge/merge_engine.hpp"

namespace muitare::tools {

struct ReplayResult {
  uint64_t lines = 0, bad_lines = 0, frames = 0, keyframes = 0;
  uint64_t link_decode_errors = 0, isotp_failures = 0, keyframes_partial = 0;
  std::vector<server::merge::MergeEvent> events;
  std::vector<server::merge::SubMap> submaps;
  std::vector<server::merge::CandidateView> candidates;  // every candidate connection at the end
  server::merge::MergeStats stats;
};

// update_period_s: log time between two MergeEngine::update() calls.
ReplayResult replay_log(std::istream& log, const server::merge::MergeConfig& config, double update_period_s = 1.0);

}  // namespace muitare::tools
