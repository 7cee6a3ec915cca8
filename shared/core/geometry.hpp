// Plain geometry values shared by firmware and server. Fixed-width floats, no Eigen (the MCU build
// has none); the server converts to Eigen at its boundary. A pose names its frames: a Pose3f used as
// T_target_source maps source coordinates into target (e.g. T_A_sensor: sensor into agent frame A_i).
#pragma once

#include <cstdint>

namespace muitare {

using TimeUs = uint64_t;  // microseconds on the injected clock of whoever holds it

struct Vec3f {
  float x = 0, y = 0, z = 0;  // metres
};

// Unit quaternion, Hamilton convention, w first.
struct Quatf {
  float w = 1, x = 0, y = 0, z = 0;
};

struct Pose3f {
  Vec3f t;  // translation, metres
  Quatf q;  // rotation
};

// One lidar return in the sensor frame (x forward, y left, z up).
struct LidarPoint {
  float x = 0, y = 0, z = 0;  // metres, sensor frame
  uint8_t ring = 0;           // laser channel, 0 = lowest elevation
  uint8_t reserved = 0;
  uint16_t azimuth_cdeg = 0;  // 0..35999, centidegrees, counter-clockwise from x
};

// A planar pose in an agent frame A_i, the form paths and odometry take on the wire.
struct Pose2f {
  float x = 0, y = 0;  // metres
  float yaw = 0;       // radians, counter-clockwise from x
};

}  // namespace muitare
