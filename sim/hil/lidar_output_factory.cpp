#include "sim/hil/lidar_output_factory.hpp"

namespace muitare::sim::hil {

std::unique_ptr<LidarOutput> make_lidar_output(int port_base, int robots, int columns, std::string* error) {
  (void)robots;
  (void)columns;
  (void)error;
  // The VLP-16 emitter (sim/hil/vlp16_emitter, H1) is not in the tree yet: no packets until it lands.
  (void)port_base;
  return std::make_unique<NullLidarOutput>();
}

}  // namespace muitare::sim::hil
