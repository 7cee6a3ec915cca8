// Ground truth for judging a replay's merges: each agent's true odometry origin T_W_A in the world frame,
// and its true trajectory when known. Read from the file `muitare-sim hil --ground-truth FILE` writes (its
// robots[].node, robots[].start {x, y, z, yaw} and robots[].trajectory) or from `muitare-merge-truth`
// (start only, for a simulation run's world and seed).
// Pure: text in, value out.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>

#include "server/cli/ground_truth.hpp"
#include "server/mapping/keyframe.hpp"
#include "server/report/merge_error.hpp"
#include "tools/merge-replay/replay.hpp"

namespace muitare::tools {

struct ReplayTruth {
  std::map<server::AgentId, Eigen::Isometry3d> T_W_A;  // first session of each agent (no reboots)
  // The robots' true trajectories when the file has them (`muitare-sim hil`'s, on CLOCK_REALTIME like
  // its candump log): merges are then judged at their overlap, else against the start poses only.
  std::optional<server::cli::GroundTruth> trajectories;
};

// nullopt with the reason in `error` when the text is not such a JSON object.
std::optional<ReplayTruth> parse_replay_truth(const std::string& text, std::string* error);

// A replayed merge (or candidate) of segment b into a, judged at its overlap when the truth has
// trajectories that cover the log's keyframes (keyframes that arrived by until_log_s, log clock),
// and against the start poses when it has them.
server::MergeJudgement judge_replayed(const ReplayResult& replay, const ReplayTruth& truth, const server::SegmentId& a,
                                      const server::SegmentId& b, const Eigen::Isometry3d& T_Aa_Ab,
                                      double until_log_s);

}  // namespace muitare::tools
