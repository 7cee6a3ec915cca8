#include "sim/hil/lidar_output_factory.hpp"

#include <stdexcept>
#include <vector>

#include "sim/hil/vlp16_emitter.hpp"

namespace muitare::sim::hil {

namespace {

// One VLP-16 (sim/hil/vlp16_emitter.hpp) per robot, robot i to 127.0.0.1:(port_base + i).
class Vlp16LidarOutput final : public LidarOutput {
 public:
  void emit(int robot, const LidarChunk& chunk, uint64_t t_unix_us) override {
    emitters_[static_cast<size_t>(robot)]->emit(chunk, t_unix_us);
  }
  LidarOutputCounters counters(int robot) const override {
    const Vlp16Emitter& e = *emitters_[static_cast<size_t>(robot)];
    return LidarOutputCounters{e.packets_sent(), e.send_errors()};
  }
  std::vector<std::unique_ptr<Vlp16Emitter>> emitters_;
};

}  // namespace

std::unique_ptr<LidarOutput> make_lidar_output(int port_base, int robots, int columns, double rotation_hz,
                                               std::string* error) {
  if (port_base == 0) return std::make_unique<NullLidarOutput>();
  auto out = std::make_unique<Vlp16LidarOutput>();
  try {
    for (int i = 0; i < robots; ++i) {
      out->emitters_.push_back(std::make_unique<Vlp16Emitter>(static_cast<uint16_t>(port_base + i), columns, rotation_hz));
      if (!out->emitters_.back()->ok()) {
        if (error) *error = std::string("UDP socket for port ") + std::to_string(port_base + i) + ": " + out->emitters_.back()->error();
        return nullptr;
      }
    }
  } catch (const std::invalid_argument& e) {
    if (error) *error = e.what();
    return nullptr;
  }
  return out;
}

}  // namespace muitare::sim::hil
