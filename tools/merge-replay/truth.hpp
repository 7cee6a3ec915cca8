// Ground truth for judging a replay's merges: each agent's true odometry origin T_W_A in the world frame.
// Read from the file `muitare-sim hil --ground-truth FILE` writes (its robots[].node and robots[].start
// {x, y, z, yaw}) or from `muitare-merge-truth` (the same keys, for a simulation run's world and seed).
// Pure: text in, value out.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>

#include "server/mapping/keyframe.hpp"

namespace muitare::tools {

struct ReplayTruth {
  std::map<server::AgentId, Eigen::Isometry3d> T_W_A;  // first session of each agent (no reboots)
};

// nullopt with the reason in `error` when the text is not such a JSON object.
std::optional<ReplayTruth> parse_replay_truth(const std::string& text, std::string* error);

}  // namespace muitare::tools
