#include "sim/hil/drive_bus.hpp"

#include "shared/protocol/ids.hpp"

namespace muitare::sim::hil {

DriveBus::DriveBus(can::Port& port, int agents, const DriveNodeConfig& base_config) : port_(port) {
  for (int k = 1; k <= agents; ++k) {
    DriveNodeConfig c = base_config;
    c.agent = static_cast<protocol::NodeId>(k);
    nodes_.push_back(std::make_unique<DriveNode>(port, c));
  }
}

size_t DriveBus::poll(TimeUs now_us, size_t max_frames) {
  size_t n = 0;
  can::Frame f;
  while (n < max_frames) {
    const can::ReceiveResult r = port_.receive(f, nullptr);
    if (r == can::ReceiveResult::kEmpty) return n;
    if (r == can::ReceiveResult::kError) {
      ++counters_.rx_errors;
      return n;
    }
    ++n;
    route(f, now_us);
  }
  ++counters_.budget_exhausted;
  return n;
}

void DriveBus::route(const can::Frame& frame, TimeUs now_us) {
  ++counters_.frames_rx;
  protocol::CanId id;
  if (protocol::decode_id(frame, id) != Status::kOk) {
    ++counters_.not_protocol;
    return;
  }
  bool taken = false;
  if (id.dst == protocol::kBroadcast) {
    for (auto& node : nodes_) taken = node->on_frame(frame, now_us) || taken;
  } else if (protocol::is_drive(id.dst)) {
    const int robot = protocol::agent_of_drive(id.dst) - 1;
    if (robot >= 0 && robot < size()) taken = nodes_[static_cast<size_t>(robot)]->on_frame(frame, now_us);
  }
  if (taken)
    ++counters_.for_drives;
  else
    ++counters_.other_traffic;
}

DriveCounters DriveBus::drive_totals() const {
  DriveCounters t;
  for (const auto& n : nodes_) {
    const DriveCounters& c = n->counters();
    t.commands_applied += c.commands_applied;
    t.commands_malformed += c.commands_malformed;
    t.commands_clamped += c.commands_clamped;
    t.commands_rejected += c.commands_rejected;
    t.frames_unknown += c.frames_unknown;
    t.timeouts += c.timeouts;
    t.stalls += c.stalls;
    t.emergency_stops += c.emergency_stops;
    t.odometry_sent += c.odometry_sent;
    t.attitude_sent += c.attitude_sent;
    t.status_sent += c.status_sent;
    t.tx_failures += c.tx_failures;
  }
  return t;
}

}  // namespace muitare::sim::hil
