#include "sim/hil/ground_truth_log.hpp"

#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

namespace muitare::sim::hil {

namespace {

nlohmann::json pose_json(const PoseSample& p, bool with_time) {
  nlohmann::json j;
  if (with_time) j["t_unix_s"] = p.t_unix_s;
  j["x"] = p.x;
  j["y"] = p.y;
  j["z"] = p.z;
  j["yaw"] = p.yaw;
  return j;
}

}  // namespace

GroundTruthLog::GroundTruthLog(std::string world, uint64_t seed, double explorable_volume_m3, int robots)
    : world_(std::move(world)),
      seed_(seed),
      explorable_m3_(explorable_volume_m3),
      starts_(static_cast<size_t>(robots)),
      trajectories_(static_cast<size_t>(robots)) {}

void GroundTruthLog::set_start(int robot, const PoseSample& T_W_Ai) { starts_.at(static_cast<size_t>(robot)) = T_W_Ai; }
void GroundTruthLog::add_pose(int robot, const PoseSample& T_W_base) {
  trajectories_.at(static_cast<size_t>(robot)).push_back(T_W_base);
}
void GroundTruthLog::add_volume(const VolumeSample& sample) { timeline_.push_back(sample); }

std::string GroundTruthLog::to_json() const {
  nlohmann::json j;
  j["world"] = world_;
  j["seed"] = seed_;
  j["explorable_volume_m3"] = explorable_m3_;
  j["clock"] = "unix";
  j["realtime_factor"] = realtime_factor_;
  j["timeline"] = nlohmann::json::array();
  for (const VolumeSample& v : timeline_) j["timeline"].push_back({{"t_unix_s", v.t_unix_s}, {"explored_m3", v.explored_m3}});
  j["robots"] = nlohmann::json::array();
  for (size_t i = 0; i < trajectories_.size(); ++i) {
    nlohmann::json r;
    r["node"] = i + 1;
    r["start"] = pose_json(starts_[i], false);
    r["trajectory"] = nlohmann::json::array();
    for (const PoseSample& p : trajectories_[i]) r["trajectory"].push_back(pose_json(p, true));
    j["robots"].push_back(std::move(r));
  }
  return j.dump();
}

bool GroundTruthLog::write_file(const std::string& path, std::string* error) const {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) {
      if (error) *error = "cannot write " + tmp;
      return false;
    }
    out << to_json() << '\n';
    out.flush();
    if (!out) {
      if (error) *error = "write failed: " + tmp;
      return false;
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    if (error) *error = "cannot rename " + tmp + " to " + path;
    return false;
  }
  return true;
}

}  // namespace muitare::sim::hil
