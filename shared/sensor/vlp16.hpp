// Velodyne VLP-16 data packets (VLP-16 User Manual, ch. 9 "Sensor Data"): the 1206-byte UDP payload
// the sensor sends to port 2368, an encoder (the simulator plays the sensor with it) and a validating
// decoder (the agent reads a real or simulated sensor with it). Pure: bytes in, values out.
//
// Payload layout (all little endian):
//   12 blocks x 100 bytes at offset 100*k:
//     0xFF 0xEE flag, uint16 azimuth (0.01 deg, 0..35999),
//     32 channels x (uint16 distance in 2 mm units, 0 = no return; uint8 reflectivity):
//     channels 0..15 = firing 1 (lasers 0..15), channels 16..31 = firing 2 (lasers 0..15)
//   uint32 timestamp at 1200: microseconds past the hour of the first firing of the packet
//   return mode byte at 1204 (0x37 strongest, 0x38 last, 0x39 dual), product id at 1205 (0x22 VLP-16)
// Single return: 24 firings, a block's azimuth is that of its first firing; the second firing's
// azimuth is interpolated half way to the next block (the last block uses the previous step).
// Dual return: blocks come in pairs with the same azimuth; the even block holds the last return, the
// odd one the strongest (or second strongest) return: 12 firings a packet, two returns each.
//
// Frames. The sensor's own frame V: x = the sensor's azimuth-0 direction, y left, z up (the frame the
// ROS driver uses); the packet azimuth turns clockwise seen from above (the head spins clockwise), so a
// laser of elevation w at packet azimuth a points along (cos w cos a, -cos w sin a, sin w). The points
// leave the decoder in the agent's sensor frame S (shared/core/geometry.hpp: x forward, y left, z up,
// azimuth counter-clockwise): T_S_V is the mount, identity when upright, a half turn about x when the
// sensor hangs upside down (then the head turns counter-clockwise seen from above, as the simulator's
// lidar does; the VLP-16's elevations are symmetric, so both mounts give the same 16 rings in S).
#pragma once

#include <cstddef>
#include <cstdint>

#include "shared/core/geometry.hpp"
#include "shared/core/status.hpp"

namespace muitare::sensor::vlp16 {

constexpr size_t kPacketBytes = 1206;
constexpr size_t kBlocks = 12;
constexpr size_t kBlockBytes = 100;
constexpr size_t kLasers = 16;
constexpr size_t kFiringsPerBlock = 2;
constexpr size_t kMaxFiringsPerPacket = kBlocks * kFiringsPerBlock;  // 24 (single return)
constexpr size_t kMaxPointsPerPacket = kMaxFiringsPerPacket * kLasers;  // 384
constexpr size_t kTimestampOffset = 1200;
constexpr size_t kReturnModeOffset = 1204;
constexpr size_t kProductIdOffset = 1205;
constexpr uint8_t kFlag0 = 0xFF, kFlag1 = 0xEE;  // block start, 0xEEFF as a little-endian uint16
constexpr uint8_t kProductVlp16 = 0x22;           // also the Puck LITE (same elevations)
constexpr uint16_t kAzimuthFull = 36000;          // centidegrees in a turn
constexpr uint32_t kMicrosPerHour = 3'600'000'000u;
constexpr float kDistanceUnitM = 0.002f;
constexpr double kLaserPeriodUs = 2.304;   // between two lasers of a firing
constexpr double kFiringCycleUs = 55.296;  // between two firings (16 x 2.304 + 18.43 recharge)
// Largest azimuth step between consecutive blocks the decoder accepts: a real VLP-16 steps 0.2-0.8 deg
// (5-20 Hz); the simulator's coarsest lidar (90 columns) steps 8 deg. Larger steps mean corrupt bytes.
constexpr uint16_t kMaxBlockStepCdeg = 1000;

enum class ReturnMode : uint8_t { kStrongest = 0x37, kLast = 0x38, kDual = 0x39 };

// Elevation (degrees) of each laser id, in the order of the channels in a firing.
constexpr int8_t kElevationDeg[kLasers] = {-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15};

enum class Mount : uint8_t {
  kUpright,   // T_S_V = identity
  kInverted,  // T_S_V = rotation by pi about x (upside down); the simulator's lidar is this
};

// One data block as on the wire.
struct Block {
  uint16_t azimuth_cdeg = 0;                            // sensor azimuth (frame V, clockwise)
  uint16_t distance[kFiringsPerBlock][kLasers] = {};    // 2 mm units, 0 = no return
  uint8_t reflectivity[kFiringsPerBlock][kLasers] = {};
};

struct Packet {
  Block blocks[kBlocks];
  uint32_t timestamp_us = 0;  // microseconds past the hour, first firing of the packet
  ReturnMode mode = ReturnMode::kStrongest;
  uint8_t product_id = kProductVlp16;
};

// Why the decoder refused a packet (one counter each in DecodeCounters).
enum class Reject : uint8_t {
  kNone = 0,
  kLength,        // payload not exactly 1206 bytes
  kFlag,          // a block does not start with 0xFF 0xEE
  kAzimuth,       // an azimuth >= 36000 (e.g. 65535)
  kAzimuthStep,   // blocks going backwards or jumping more than kMaxBlockStepCdeg (dual: pair differs)
  kReturnMode,    // return-mode byte not 0x37/0x38/0x39
  kProduct,       // product id not a VLP-16
  kTimestamp,     // timestamp not below one hour
};
const char* to_string(Reject reason);

// Writes the 1206 bytes of `packet` into out[0..kPacketBytes). kInvalidArgument when `capacity` is too
// small or a field is out of its range (azimuth >= 36000, timestamp >= one hour, unknown mode).
Status encode(const Packet& packet, uint8_t* out, size_t capacity);

// Validates and decodes a payload. kMalformed (with `why` set when non-null) for anything a VLP-16 does
// not send; never reads beyond `size` bytes. On failure `out` is unspecified.
Status decode(const uint8_t* data, size_t size, Packet& out, Reject* why = nullptr);

// One firing of the 16 lasers at one azimuth, in time order within the packet.
struct Firing {
  uint16_t azimuth_cdeg = 0;           // sensor azimuth (frame V, clockwise), interpolated per firing
  const uint16_t* distance = nullptr;  // [kLasers], into the packet
  const uint8_t* reflectivity = nullptr;
};

// The firings of a decoded packet: 24 (single return) or 12 (dual: the last return of each pair;
// `strongest` set to true takes the odd blocks' return instead). Returns the count written to out.
size_t firings(const Packet& packet, Firing (&out)[kMaxFiringsPerPacket], bool strongest = false);

// The sensor-frame point of laser `laser` at sensor azimuth `azimuth_cdeg` and distance `distance_2mm`
// (nonzero), with ring (0 = lowest elevation in S) and azimuth_cdeg in S (counter-clockwise).
LidarPoint to_point(uint8_t laser, uint16_t azimuth_cdeg, uint16_t distance_2mm, Mount mount);

// The points of one firing (lasers with a return, in laser order) into out[0..16); returns how many.
size_t firing_points(const Firing& firing, Mount mount, LidarPoint (&out)[kLasers]);

// The inverse used by the encoder: which laser and sensor azimuth a ray of S (ring, azimuth in S) is.
uint8_t laser_of_ring(uint8_t ring, Mount mount);
uint16_t sensor_azimuth_of(uint16_t azimuth_s_cdeg, Mount mount);

// Distance in 2 mm units for a range in metres: rounded; 0 (no return) when not representable.
uint16_t distance_units(float range_m);

}  // namespace muitare::sensor::vlp16
