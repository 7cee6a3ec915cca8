// The lidar output of a hil run: VLP-16 data packets over UDP to 127.0.0.1:(port_base + robot), or
// none when port_base is 0.
#pragma once

#include <memory>
#include <string>

#include "sim/hil/lidar_output.hpp"

namespace muitare::sim::hil {

// nullptr on failure (a socket that cannot be opened), with the reason in *error.
std::unique_ptr<LidarOutput> make_lidar_output(int port_base, int robots, int columns, std::string* error);

}  // namespace muitare::sim::hil
