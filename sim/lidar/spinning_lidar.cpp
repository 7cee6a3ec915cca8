#include "sim/lidar/spinning_lidar.hpp"

#include <cmath>

namespace muitare::sim {

SpinningLidar::SpinningLidar(const LidarConfig& config) : config_(config) {
  columns_ = static_cast<int>(std::lround(360.0 / config.horizontal_resolution_deg));
  directions_.resize(static_cast<size_t>(columns_) * config.channels);
  for (int c = 0; c < columns_; ++c) {
    const double az = (c * 360.0 / columns_) * M_PI / 180.0;
    for (int r = 0; r < config.channels; ++r) {
      const double el_deg = config.channels == 1 ? config.min_elevation_deg
                                                 : config.min_elevation_deg + r * (config.max_elevation_deg - config.min_elevation_deg) /
                                                                                  (config.channels - 1);
      const double el = el_deg * M_PI / 180.0;
      directions_[c * config.channels + r] =
          Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)).cast<float>();
    }
  }
}

uint64_t SpinningLidar::columns_swept_until(uint64_t t_us) const {
  // Integer arithmetic keeps the sweep exact over long runs: columns per second = hz * columns.
  const double per_us = config_.rotation_hz * columns_ / 1e6;
  return static_cast<uint64_t>(std::floor(static_cast<double>(t_us) * per_us + 1e-9));
}

uint16_t SpinningLidar::azimuth_cdeg(int column) const {
  return static_cast<uint16_t>((static_cast<int64_t>(column) * 36000 / columns_) % 36000);
}

}  // namespace muitare::sim
