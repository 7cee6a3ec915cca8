// The spinning multi-channel lidar's geometry and timing: which columns a sweep over a time interval
// covers, and each ray's unit direction in the sensor frame (x forward, y left, z up; azimuth counter-
// clockwise from x; ring 0 lowest). Pure: no world, no noise.
#pragma once

#include "sim/scenario_config.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace muitare::sim {

class SpinningLidar {
 public:
  explicit SpinningLidar(const LidarConfig& config);

  int columns() const { return columns_; }
  int channels() const { return config_.channels; }
  const LidarConfig& config() const { return config_; }
  // Columns swept since the start (t = 0) up to sim time t_us: floor(t * hz * columns).
  uint64_t columns_swept_until(uint64_t t_us) const;
  // Direction of (column, ring), unit length, sensor frame.
  const Eigen::Vector3f& direction(int column, int ring) const { return directions_[column * config_.channels + ring]; }
  const Eigen::Vector3f* column_directions(int column) const { return &directions_[column * config_.channels]; }
  uint16_t azimuth_cdeg(int column) const;

 private:
  LidarConfig config_;
  int columns_ = 0;
  std::vector<Eigen::Vector3f> directions_;
};

}  // namespace muitare::sim
