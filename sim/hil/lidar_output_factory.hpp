// The lidar output of a hil run: VLP-16 data packets over UDP to 127.0.0.1:(port_base + robot), or
// none when port_base is 0.
#pragma once

#include <memory>
#include <string>

#include "sim/hil/lidar_output.hpp"

namespace muitare::sim::hil {

// nullptr on failure (a socket that cannot be opened), with the reason in *error.
// columns and rotation_hz: the simulated lidar's (one column = one VLP-16 firing).
std::unique_ptr<LidarOutput> make_lidar_output(int port_base, int robots, int columns, double rotation_hz,
                                               std::string* error);

}  // namespace muitare::sim::hil
