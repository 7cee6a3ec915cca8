// Offline replay of a candump log (can-utils `candump -l` format) through the server's link (ISO-TP
// reassembly, keyframe chunks) and the merge engine. Agent poses: the latest OdometryPose each agent
// reported, else the pose of its latest keyframe.
#pragma once

#include <istream>
#include <map>
#include <vector>

#include "server/merge/merge_engine.hpp"
#include "server/report/merge_error.hpp"

namespace muitare::tools {

// What a judge needs of one segment to judge merges at their overlap (server/report/merge_error.hpp):
// each accepted keyframe's sensor position and arrival, and the agent's reported odometry over time,
// all on the log's clock (CLOCK_REALTIME seconds for a hardware-in-loop log).
struct ReplaySegmentTimes {
  std::vector<std::pair<double, Eigen::Vector3d>> keyframes;  // (log time, p_A), in arrival order
  server::PoseTrack odometry;                                 // T_A_B from OdometryPose frames
};

struct ReplayResult {
  uint64_t lines = 0, bad_lines = 0, frames = 0, keyframes = 0;
  uint64_t link_decode_errors = 0, isotp_failures = 0, keyframes_partial = 0;
  std::vector<server::merge::MergeEvent> events;
  std::vector<server::merge::SubMap> submaps;
  std::vector<server::merge::CandidateView> candidates;  // every candidate connection at the end
  server::merge::MergeStats stats;
  std::map<server::SegmentId, ReplaySegmentTimes> segment_times;
  double log_start_s = 0;  // the log's time of its first frame: event times are seconds after it
};

// update_period_s: log time between two MergeEngine::update() calls.
ReplayResult replay_log(std::istream& log, const server::merge::MergeConfig& config, double update_period_s = 1.0);

}  // namespace muitare::tools
