// The ground truth of a hardware-in-loop run, as `muitare-sim hil --ground-truth FILE` writes it at exit
// (format: /tmp/prompts/hil_contract.md, kept in docs/hil.md): the world's explorable volume, the explored
// volume over time and each robot's true trajectory, all on CLOCK_REALTIME seconds. The server reads it
// at shutdown to fill the report's ground-truth fields. Pure: text in, value out.
#pragma once

#include <Eigen/Geometry>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace muitare::server::cli {

struct TruthPose {
  double t_unix_s = 0;
  double x = 0, y = 0, z = 0, yaw = 0;  // the robot base in the world frame W
};

struct GroundTruth {
  std::string world;
  std::optional<double> explorable_volume_m3;
  std::vector<std::pair<double, double>> explored;          // (t_unix_s, explored_m3), sorted by time
  std::map<int, std::vector<TruthPose>> trajectories;       // by node id, sorted by time
};

// Parses the file's text; nullopt with the reason in `error` when it is not the expected JSON.
std::optional<GroundTruth> parse_ground_truth(const std::string& text, std::string* error);
std::optional<GroundTruth> read_ground_truth(const std::string& path, std::string* error);

// Explored volume at a time: the last sample at or before it (0 before the first, nullopt when empty).
std::optional<double> explored_at(const GroundTruth& truth, double t_unix_s);

// The robot's true base pose T_W_B at a time, interpolated between samples (held at the ends);
// nullopt when the node has no trajectory.
std::optional<Eigen::Isometry3d> T_W_B_at(const GroundTruth& truth, int node, double t_unix_s);

// Length of the node's true path in metres (0 when unknown).
double path_length_m(const GroundTruth& truth, int node);

}  // namespace muitare::server::cli
