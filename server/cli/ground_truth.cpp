#include "server/cli/ground_truth.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace muitare::server::cli {
namespace {

double number(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) throw std::runtime_error(std::string("missing number '") + key + "'");
  const double v = it->get<double>();
  if (!std::isfinite(v)) throw std::runtime_error(std::string("'") + key + "' is not finite");
  return v;
}

Eigen::Isometry3d pose_of(const TruthPose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(p.x, p.y, p.z);
  return T;
}

}  // namespace

std::optional<GroundTruth> parse_ground_truth(const std::string& text, std::string* error) {
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    if (!j.is_object()) throw std::runtime_error("not a JSON object");
    GroundTruth g;
    if (auto it = j.find("world"); it != j.end() && it->is_string()) g.world = it->get<std::string>();
    if (auto it = j.find("clock"); it != j.end() && (!it->is_string() || it->get<std::string>() != "unix"))
      throw std::runtime_error("clock is not \"unix\"");
    if (j.contains("explorable_volume_m3")) g.explorable_volume_m3 = number(j, "explorable_volume_m3");
    if (auto it = j.find("timeline"); it != j.end()) {
      if (!it->is_array()) throw std::runtime_error("timeline is not an array");
      for (const auto& row : *it) g.explored.emplace_back(number(row, "t_unix_s"), number(row, "explored_m3"));
    }
    std::sort(g.explored.begin(), g.explored.end());
    if (auto it = j.find("robots"); it != j.end()) {
      if (!it->is_array()) throw std::runtime_error("robots is not an array");
      for (const auto& robot : *it) {
        const double node = number(robot, "node");
        if (node < 1 || node > 255 || node != std::floor(node)) throw std::runtime_error("robot node out of range");
        auto& traj = g.trajectories[static_cast<int>(node)];
        const auto t = robot.find("trajectory");
        if (t == robot.end() || !t->is_array()) throw std::runtime_error("robot without a trajectory array");
        for (const auto& s : *t)
          traj.push_back({number(s, "t_unix_s"), number(s, "x"), number(s, "y"), number(s, "z"), number(s, "yaw")});
        std::sort(traj.begin(), traj.end(), [](const TruthPose& a, const TruthPose& b) { return a.t_unix_s < b.t_unix_s; });
      }
    }
    return g;
  } catch (const std::exception& e) {
    if (error != nullptr) *error = std::string("ground truth: ") + e.what();
    return std::nullopt;
  }
}

std::optional<GroundTruth> read_ground_truth(const std::string& path, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    if (error != nullptr) *error = "ground truth: cannot read " + path;
    return std::nullopt;
  }
  std::stringstream s;
  s << in.rdbuf();
  return parse_ground_truth(s.str(), error);
}

std::optional<double> explored_at(const GroundTruth& truth, double t_unix_s) {
  if (truth.explored.empty()) return std::nullopt;
  double v = 0;
  for (const auto& [t, m3] : truth.explored) {
    if (t > t_unix_s) break;
    v = m3;
  }
  return v;
}

std::optional<Eigen::Isometry3d> T_W_B_at(const GroundTruth& truth, int node, double t_unix_s) {
  const auto it = truth.trajectories.find(node);
  if (it == truth.trajectories.end() || it->second.empty()) return std::nullopt;
  const auto& traj = it->second;
  if (t_unix_s <= traj.front().t_unix_s) return pose_of(traj.front());
  if (t_unix_s >= traj.back().t_unix_s) return pose_of(traj.back());
  const auto hi = std::upper_bound(traj.begin(), traj.end(), t_unix_s,
                                   [](double t, const TruthPose& p) { return t < p.t_unix_s; });
  const TruthPose& b = *hi;
  const TruthPose& a = *(hi - 1);
  const double span = b.t_unix_s - a.t_unix_s;
  const double u = span > 0 ? (t_unix_s - a.t_unix_s) / span : 0.0;
  TruthPose p;
  p.x = a.x + u * (b.x - a.x);
  p.y = a.y + u * (b.y - a.y);
  p.z = a.z + u * (b.z - a.z);
  p.yaw = a.yaw + u * std::remainder(b.yaw - a.yaw, 2 * M_PI);
  return pose_of(p);
}

double path_length_m(const GroundTruth& truth, int node) {
  const auto it = truth.trajectories.find(node);
  if (it == truth.trajectories.end()) return 0;
  double d = 0;
  for (size_t i = 1; i < it->second.size(); ++i) {
    const auto& a = it->second[i - 1];
    const auto& b = it->second[i];
    d += std::sqrt((b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y) + (b.z - a.z) * (b.z - a.z));
  }
  return d;
}

}  // namespace muitare::server::cli
