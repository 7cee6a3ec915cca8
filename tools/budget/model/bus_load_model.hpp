// Bus load of N agents in the CAN timing model, worst case: every agent streams keyframes at its full
// token-bucket budget and the periodic traffic of both directions runs at its configured rate. The
// frames are the real ones (protocol encoders, the ISO-TP endpoints with their flow control), their
// durations the in-process bus's timing model (shared/bus/mem/frame_timing.hpp). A pure function:
// values in, a result struct out. Load is bus occupancy (sum of frame durations per second); it says
// nothing about the latency of one frame under arbitration.
#pragma once

#include <cstdint>

#include "shared/bus/mem/frame_timing.hpp"

namespace muitare::budget {

struct BusTrafficConfig {
  uint32_t keyframe_bytes_per_s = 40000;  // the firmware's token-bucket budget per agent (sim default)
  uint32_t points_per_chunk = 160;        // firmware config::kPointsPerChunk: one ISO-TP message each
  double pose_hz = 10;                    // OdometryPose, agent -> server
  double heartbeat_hz = 2;                // Heartbeat, agent -> server, each acked by the server
  double path_hz = 1;                     // replanning: one path per agent per second, server -> agent
  uint32_t path_waypoints = 128;          // a full path (the most the protocol sends at once)
  bool classic = false;                   // classic CAN (TX_DL 8, no BRS) instead of CAN FD (TX_DL 64)
  bus::BitRates rates;                    // 1 Mbit/s nominal, 5 Mbit/s data (ignored data rate if classic)
  bus::StuffingModel stuffing = bus::StuffingModel::kWorstCase;  // an upper bound on stuff bits
};

// Bus time (ns) one agent causes per second of operation, by traffic kind.
struct AgentBusTime {
  uint64_t keyframe_ns_per_chunk = 0;  // one chunk's ISO-TP transfer (data frames, flow control) and its KeyframeAck
  uint32_t frames_per_chunk = 0;
  uint32_t chunk_bytes = 0;
  double keyframe_ns = 0;   // per second, at the full budget
  double pose_ns = 0;
  double heartbeat_ns = 0;  // heartbeat and the server's ack
  double path_ns = 0;       // path transfer, its flow control and the agent's ack
  double total_ns() const { return keyframe_ns + pose_ns + heartbeat_ns + path_ns; }
};

struct BusLoad {
  AgentBusTime per_agent;
  double load_percent = 0;  // N agents: N x per agent / 1 s, in percent
};

// Load for `agents` agents (0 gives 0). The per-agent figure is the same for every agent (node ids only
// change identifier bits, which the worst-case stuffing model does not look at).
BusLoad bus_load(const BusTrafficConfig& cfg, int agents);

// The largest number of agents whose load stays at or below `limit_percent` (0 if even one does not).
int max_agents_within(const BusTrafficConfig& cfg, double limit_percent);

}  // namespace muitare::budget
