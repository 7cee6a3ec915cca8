// Every compile-time capacity of the agent firmware, in one place. The core's buffers are members of
// the Agent object sized from these constants; nothing allocates after Agent::init(). Changing a
// figure here changes RAM use on the MCU: `firmware/mcu/run` prints the resulting size as BENCH lines
// (budget: data+bss+stack <= 96 KiB on a 128 KiB STM32F4-class part).
#pragma once

#include <cstddef>
#include <cstdint>

namespace muitare::firmware::config {

// Points a lidar source hands over in one chunk (the LidarSource buffer on the MCU: 256 x 16 B = 4 KiB).
// on_scan_chunk() streams, so the core itself never holds more than one point of a chunk.
inline constexpr size_t kMaxChunkPoints = 256;

// Voxels one scan may occupy before the downsampler coarsens its grid (the per-keyframe point budget
// ceiling; the runtime budget in AgentConfig may be lower). Each voxel costs 20 B of accumulator.
inline constexpr size_t kMaxKeyframePoints = 1024;

// Open-addressing index over the voxels: a power of two at least twice kMaxKeyframePoints so the load
// factor stays <= 0.5 and probes stay short (2 B per slot).
inline constexpr size_t kVoxelIndexSlots = 2048;

// The grid doubles its leaf size at most this many times per scan (leaf x 2^10 = 1024 x the base leaf,
// e.g. 0.2 m -> 205 m: any scan within the range crop fits the budget before points are dropped).
inline constexpr uint8_t kMaxCoarsenLevels = 10;

// Keyframes waiting for bandwidth. When a new one is made and the queue is full, the oldest unsent one
// is dropped and counted (stale data is worth less than fresh: bounded queue, never unbounded).
inline constexpr size_t kKeyframeQueue = 2;

// Points in one keyframe chunk (one ISO-TP message, shared/protocol/keyframe_codec.hpp): 6 B per
// quantized point plus 56 B header and CRC, so 160 points = 1016 B (5.5 % overhead, 17 CAN FD frames);
// one lost chunk loses 160 points.
inline constexpr size_t kPointsPerChunk = 160;

// ISO-TP message buffers (bytes): one outgoing keyframe chunk, one incoming path of the protocol's
// largest size (shared/protocol/path_codec.hpp: 128 waypoints = 1808 B). checked in server_link.cpp.
inline constexpr size_t kIsoTpTxBytes = 1016;
inline constexpr size_t kIsoTpRxBytes = 1808;

// Waypoints in one path from the server (the protocol's maximum, so no valid path is refused).
inline constexpr size_t kMaxPathWaypoints = 128;

// Scheduler: tasks it can hold and the timing histogram it keeps per task.
inline constexpr size_t kMaxTasks = 4;
inline constexpr size_t kTimingBuckets = 128;  // 4 per octave up to 2^32 ticks

// Hard cap on the follower's speed whatever the configuration says (metres per second).
inline constexpr float kTopSpeedMps = 3.0f;

static_assert((kVoxelIndexSlots & (kVoxelIndexSlots - 1)) == 0, "index slots must be a power of two");
static_assert(kVoxelIndexSlots >= 2 * kMaxKeyframePoints, "keep the voxel index at most half full");
static_assert(kMaxKeyframePoints < 0xFFFF, "voxel indices are uint16");

}  // namespace muitare::firmware::config
