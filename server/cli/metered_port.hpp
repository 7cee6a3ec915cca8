// A can::Port in front of the server's bus port that meters the traffic the server sees: payload bytes
// per sending node (an agent's bandwidth), bus occupancy from the frames' bit timing (every frame on
// the bus reaches the server, its own through send()), and frames from nodes that are neither the
// server, an agent nor a drive controller (a stranger flooding the bus). Counting only: every frame
// passes through unchanged.
#pragma once

#include <array>
#include <cstdint>

#include "shared/bus/mem/frame_timing.hpp"
#include "shared/can/can_port.hpp"

namespace muitare::server::cli {

struct TrafficCounters {
  std::array<uint64_t, 256> payload_bytes_from{};  // by source node id (29-bit catalog ids)
  std::array<uint64_t, 256> frames_from{};
  uint64_t bus_ns = 0;               // bus occupancy of every frame seen, at the configured rates
  uint64_t frames_unknown_node = 0;  // source is not server/agent/drive
  uint64_t frames_not_catalog = 0;   // 11-bit or otherwise undecodable identifiers
};

class MeteredPort final : public can::Port {
 public:
  MeteredPort(can::Port& inner, const bus::BitRates& rates) : inner_(inner), rates_(rates) {}

  can::SendResult send(const can::Frame& frame, TimeUs deadline_us) override;
  can::ReceiveResult receive(can::Frame& out, TimeUs* timestamp_us) override;
  const can::PortCounters& counters() const override { return inner_.counters(); }

  const TrafficCounters& traffic() const { return traffic_; }

 private:
  void count(const can::Frame& frame);

  can::Port& inner_;
  bus::BitRates rates_;
  TrafficCounters traffic_;
};

}  // namespace muitare::server::cli
