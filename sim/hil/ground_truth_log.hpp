// The ground truth a hardware-in-loop run leaves for the server's report (the contract with
// muitare-server --ground-truth): the explored volume over time (~1 Hz), every robot's true path in the
// world frame (~5 Hz) and its true start frame, with CLOCK_REALTIME times so another process on the
// same host can line them up with its own events. Values in, JSON text out; write_file() is the only I/O.
//
// {"world": "rooms", "seed": 1, "explorable_volume_m3": 123.4, "clock": "unix", "realtime_factor": 0.99,
//  "timeline": [{"t_unix_s": ..., "explored_m3": ...}, ...],
//  "robots": [{"node": 1, "start": {"x","y","z","yaw"},
//              "trajectory": [{"t_unix_s": ..., "x": ..., "y": ..., "z": ..., "yaw": ...}, ...]}, ...]}
// explored_m3 is the explored volume inside the explorable space (<= explorable_volume_m3).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace muitare::sim::hil {

struct PoseSample {
  double t_unix_s = 0;
  double x = 0, y = 0, z = 0, yaw = 0;  // world frame W; yaw about z, radians
};

struct VolumeSample {
  double t_unix_s = 0;
  double explored_m3 = 0;
};

class GroundTruthLog {
 public:
  GroundTruthLog(std::string world, uint64_t seed, double explorable_volume_m3, int robots);

  // robot is 0-based (node = robot + 1).
  void set_start(int robot, const PoseSample& T_W_Ai);
  void add_pose(int robot, const PoseSample& T_W_base);
  void add_volume(const VolumeSample& sample);
  void set_realtime_factor(double factor) { realtime_factor_ = factor; }

  std::string to_json() const;
  // Writes FILE.tmp and renames it to FILE, so a reader never sees a half-written file. False on failure
  // (with the reason in *error).
  bool write_file(const std::string& path, std::string* error) const;

  const std::vector<VolumeSample>& timeline() const { return timeline_; }
  const std::vector<PoseSample>& trajectory(int robot) const { return trajectories_.at(static_cast<size_t>(robot)); }

 private:
  std::string world_;
  uint64_t seed_;
  double explorable_m3_;
  double realtime_factor_ = 0;
  std::vector<PoseSample> starts_;
  std::vector<std::vector<PoseSample>> trajectories_;
  std::vector<VolumeSample> timeline_;
};

}  // namespace muitare::sim::hil
