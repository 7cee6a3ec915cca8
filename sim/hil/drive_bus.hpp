// Every robot's drive node behind one bus connection: frames read from the port are routed to the drive
// they are addressed to (or to all, for a broadcast control command); the rest of the bus's traffic
// (agents and server talking) is counted and ignored, and so is anything that is not one of our frames.
// Reads are bounded per call, so a flood of frames cannot starve the simulation loop.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "shared/can/can_port.hpp"
#include "sim/hil/drive_node.hpp"

namespace muitare::sim::hil {

struct DriveBusCounters {
  uint64_t frames_rx = 0;        // every frame read
  uint64_t for_drives = 0;       // taken by a drive node (addressed to it, or broadcast control)
  uint64_t other_traffic = 0;    // valid identifiers for other nodes (agent <-> server traffic)
  uint64_t not_protocol = 0;     // 11-bit, RTR or error frames: not ours
  uint64_t rx_errors = 0;        // the port reported an error
  uint64_t budget_exhausted = 0; // poll() calls that stopped at max_frames with frames possibly left
};

class DriveBus {
 public:
  // One drive per agent node 1..agents, all sending through `port`.
  DriveBus(can::Port& port, int agents, const DriveNodeConfig& base_config);

  // Reads at most max_frames frames and routes them; returns how many were read.
  size_t poll(TimeUs now_us, size_t max_frames);
  // Routes one frame (what poll() does for each frame read).
  void route(const can::Frame& frame, TimeUs now_us);

  int size() const { return static_cast<int>(nodes_.size()); }
  DriveNode& drive(int robot) { return *nodes_.at(static_cast<size_t>(robot)); }  // 0-based robot
  const DriveNode& drive(int robot) const { return *nodes_.at(static_cast<size_t>(robot)); }
  const DriveBusCounters& counters() const { return counters_; }
  // Sums over every drive node.
  DriveCounters drive_totals() const;

 private:
  can::Port& port_;
  std::vector<std::unique_ptr<DriveNode>> nodes_;
  DriveBusCounters counters_;
};

}  // namespace muitare::sim::hil
