// Test support: a 16-ring, 360-column lidar scan of a square box room seen from its centre (walls at
// +-half_width_m, rings from -15 to +15 degrees), for tests that need a plausible full scan without a
// simulator (the firmware+server link and restart tests).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "shared/core/geometry.hpp"

namespace muitare::testing {

inline std::vector<LidarPoint> box_room_scan(double half_width_m = 5.0) {
  std::vector<LidarPoint> pts;
  for (int ring = 0; ring < 16; ++ring) {
    const double el = (-15.0 + 2.0 * ring) * M_PI / 180.0;
    for (int col = 0; col < 360; ++col) {
      const double az = col * M_PI / 180.0;
      const double dx = std::cos(az), dy = std::sin(az);
      const double t = half_width_m / std::max(std::fabs(dx), std::fabs(dy));
      LidarPoint p;
      p.x = static_cast<float>(t * dx);
      p.y = static_cast<float>(t * dy);
      p.z = static_cast<float>(t * std::tan(el));
      p.ring = static_cast<uint8_t>(ring);
      p.azimuth_cdeg = static_cast<uint16_t>(col * 100);
      pts.push_back(p);
    }
  }
  return pts;
}

}  // namespace muitare::testing
