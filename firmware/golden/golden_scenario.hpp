// The golden-vector scenario: a deterministic run of one Agent (synthetic room scans in chunks,
// hostile points among them, a kinematic robot, a minimal protocol server sending a path and acking
// heartbeats) whose outputs -- downsampled centroids, every CAN frame the agent sends (keyframe
// chunks over ISO-TP, heartbeats, acks), every velocity command -- are printed as digests, one line
// each. The host build and the Cortex-M4 image run this same code; their lines must be identical
// (firmware/mcu/golden/expected.txt holds the recorded host output).
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/core/agent.hpp"
#include "shared/core/ring_buffer.hpp"
#include "shared/protocol/isotp.hpp"

namespace muitare::firmware::golden {

using EmitFn = void (*)(const char* line);

// Timing the MCU reports (ticks of the TickSource given).
struct ScenarioTiming {
  uint64_t ingest_ticks = 0;     // inside on_scan_chunk over the whole run
  uint32_t points = 0;           // points handed to on_scan_chunk
  uint64_t end_of_scan_ticks = 0;
  uint32_t scans = 0;
};

class GoldenScenario {
 public:
  static constexpr uint32_t kScans = 25;
  static constexpr uint32_t kPointsPerScan = 28800;  // a VLP-16 scan at 0.2 degrees
  static constexpr uint32_t kRunUs = 4'000'000;

  explicit GoldenScenario(TickSource* ticks);
  GoldenScenario(const GoldenScenario&) = delete;
  GoldenScenario& operator=(const GoldenScenario&) = delete;

  // Runs the whole scenario, emitting result lines. Returns kOk or the init failure.
  Status run(EmitFn emit, ScenarioTiming* timing);
  const Agent& agent() const { return agent_; }

 private:
  using Queue = RingBuffer<can::Frame, 48>;
  class End : public can::Port {
   public:
    End(Queue& out, Queue& in) : out_(out), in_(in) {}
    can::SendResult send(const can::Frame& f, TimeUs) override;
    can::ReceiveResult receive(can::Frame& f, TimeUs* ts) override;
    const can::PortCounters& counters() const override { return c_; }
    uint32_t digest_count = 0;
    uint32_t digest = 2166136261u;  // FNV-1a over every frame sent through this end
    bool record = false;

   private:
    Queue& out_;
    Queue& in_;
    can::PortCounters c_;
  };
  class RecordingDrive : public Drive {
   public:
    void command(float v, float w) override;
    float v = 0, w = 0;
    uint32_t count = 0;
    uint32_t digest = 2166136261u;
  };

  void make_chunk(uint32_t scan, uint32_t first, uint32_t n);
  void server_step(TimeUs now, EmitFn emit);

  Queue to_server_, to_agent_;
  End agent_end_{to_server_, to_agent_};
  End server_end_{to_agent_, to_server_};
  RecordingDrive drive_;
  TickSource* ticks_;
  Agent agent_;
  protocol::isotp::Endpoint<1, config::kIsoTpTxBytes, protocol::kMaxPathBytes> server_iso_;
  LidarPoint chunk_[config::kMaxChunkPoints];
  // Robot state (world = agent frame here: it starts at the origin).
  float x_ = 0, y_ = 0, yaw_ = 0;
  uint32_t rng_ = 12345;
};

}  // namespace muitare::firmware::golden
