#include "shared/sensor/vlp16.hpp"

#include <cmath>

namespace muitare::sensor::vlp16 {
namespace {

constexpr float kPi = 3.14159265358979323846f;
constexpr float kRadPerCdeg = kPi / 18000.0f;

uint16_t get_u16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
uint32_t get_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) | (static_cast<uint32_t>(p[2]) << 16) |
         (static_cast<uint32_t>(p[3]) << 24);
}
void put_u16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
void put_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}

// Forward (clockwise) azimuth difference b - a over the wrap, 0..35999.
uint16_t forward_step(uint16_t a, uint16_t b) {
  return static_cast<uint16_t>((static_cast<uint32_t>(b) + kAzimuthFull - a) % kAzimuthFull);
}

bool known_mode(uint8_t m) {
  return m == static_cast<uint8_t>(ReturnMode::kStrongest) || m == static_cast<uint8_t>(ReturnMode::kLast) ||
         m == static_cast<uint8_t>(ReturnMode::kDual);
}

Status fail(Reject reason, Reject* why) {
  if (why != nullptr) *why = reason;
  return Status::kMalformed;
}

// cos / sin of each laser's elevation (kElevationDeg), as literals: no static initialisation on the MCU.
constexpr float kCosElevation[kLasers] = {0.965925826f, 0.999847695f, 0.974370065f, 0.998629535f, 0.981627183f, 0.996194698f, 0.987688341f, 0.992546152f, 0.992546152f, 0.987688341f, 0.996194698f, 0.981627183f, 0.998629535f, 0.974370065f, 0.999847695f, 0.965925826f};
constexpr float kSinElevation[kLasers] = {-0.258819045f, 0.017452406f, -0.224951054f, 0.052335956f, -0.190808995f, 0.087155743f, -0.156434465f, 0.121869343f, -0.121869343f, 0.156434465f, -0.087155743f, 0.190808995f, -0.052335956f, 0.224951054f, -0.017452406f, 0.258819045f};

uint8_t ring_of(uint8_t laser, Mount mount) {
  const int w = kElevationDeg[laser];
  const int elevation_s = mount == Mount::kUpright ? w : -w;
  return static_cast<uint8_t>((elevation_s + 15) / 2);
}

}  // namespace

const char* to_string(Reject reason) {
  switch (reason) {
    case Reject::kNone: return "none";
    case Reject::kLength: return "length";
    case Reject::kFlag: return "flag";
    case Reject::kAzimuth: return "azimuth";
    case Reject::kAzimuthStep: return "azimuth step";
    case Reject::kReturnMode: return "return mode";
    case Reject::kProduct: return "product";
    case Reject::kTimestamp: return "timestamp";
  }
  return "unknown";
}

Status encode(const Packet& packet, uint8_t* out, size_t capacity) {
  if (out == nullptr || capacity < kPacketBytes) return Status::kInvalidArgument;
  if (packet.timestamp_us >= kMicrosPerHour || !known_mode(static_cast<uint8_t>(packet.mode)))
    return Status::kInvalidArgument;
  for (const Block& b : packet.blocks)
    if (b.azimuth_cdeg >= kAzimuthFull) return Status::kInvalidArgument;
  for (size_t k = 0; k < kBlocks; ++k) {
    const Block& b = packet.blocks[k];
    uint8_t* p = out + k * kBlockBytes;
    p[0] = kFlag0;
    p[1] = kFlag1;
    put_u16(p + 2, b.azimuth_cdeg);
    uint8_t* c = p + 4;
    for (size_t f = 0; f < kFiringsPerBlock; ++f)
      for (size_t l = 0; l < kLasers; ++l, c += 3) {
        put_u16(c, b.distance[f][l]);
        c[2] = b.reflectivity[f][l];
      }
  }
  put_u32(out + kTimestampOffset, packet.timestamp_us);
  out[kReturnModeOffset] = static_cast<uint8_t>(packet.mode);
  out[kProductIdOffset] = packet.product_id;
  return Status::kOk;
}

Status decode(const uint8_t* data, size_t size, Packet& out, Reject* why) {
  if (why != nullptr) *why = Reject::kNone;
  if (data == nullptr || size != kPacketBytes) return fail(Reject::kLength, why);
  const uint8_t mode = data[kReturnModeOffset];
  if (!known_mode(mode)) return fail(Reject::kReturnMode, why);
  if (data[kProductIdOffset] != kProductVlp16) return fail(Reject::kProduct, why);
  const uint32_t stamp = get_u32(data + kTimestampOffset);
  if (stamp >= kMicrosPerHour) return fail(Reject::kTimestamp, why);
  for (size_t k = 0; k < kBlocks; ++k) {
    const uint8_t* p = data + k * kBlockBytes;
    if (p[0] != kFlag0 || p[1] != kFlag1) return fail(Reject::kFlag, why);
    if (get_u16(p + 2) >= kAzimuthFull) return fail(Reject::kAzimuth, why);
  }
  // The head turns one way at a bounded speed: consecutive azimuths (pairs in dual mode) step forward.
  const bool dual = mode == static_cast<uint8_t>(ReturnMode::kDual);
  const size_t stride = dual ? 2 : 1;
  for (size_t k = 0; k < kBlocks; ++k) {
    const uint16_t a = get_u16(data + k * kBlockBytes + 2);
    if (dual && k % 2 == 1 && a != get_u16(data + (k - 1) * kBlockBytes + 2)) return fail(Reject::kAzimuthStep, why);
    if (k >= stride && k % stride == 0 &&
        forward_step(get_u16(data + (k - stride) * kBlockBytes + 2), a) > kMaxBlockStepCdeg)
      return fail(Reject::kAzimuthStep, why);
  }
  for (size_t k = 0; k < kBlocks; ++k) {
    const uint8_t* p = data + k * kBlockBytes;
    Block& b = out.blocks[k];
    b.azimuth_cdeg = get_u16(p + 2);
    const uint8_t* c = p + 4;
    for (size_t f = 0; f < kFiringsPerBlock; ++f)
      for (size_t l = 0; l < kLasers; ++l, c += 3) {
        b.distance[f][l] = get_u16(c);
        b.reflectivity[f][l] = c[2];
      }
  }
  out.timestamp_us = stamp;
  out.mode = static_cast<ReturnMode>(mode);
  out.product_id = data[kProductIdOffset];
  return Status::kOk;
}

size_t firings(const Packet& packet, Firing (&out)[kMaxFiringsPerPacket], bool strongest) {
  const bool dual = packet.mode == ReturnMode::kDual;
  const size_t stride = dual ? 2 : 1;
  const size_t azimuths = kBlocks / stride;  // 12 or 6 distinct block azimuths
  size_t n = 0;
  for (size_t i = 0; i < azimuths; ++i) {
    const size_t k = i * stride;
    const Block& b = packet.blocks[dual && strongest ? k + 1 : k];
    const uint16_t a = packet.blocks[k].azimuth_cdeg;
    // The second firing is half a block later: half way to the next block (the last block: half the
    // previous step), as the manual's interpolation prescribes.
    const uint16_t step = i + 1 < azimuths ? forward_step(a, packet.blocks[k + stride].azimuth_cdeg)
                                           : forward_step(packet.blocks[k - stride].azimuth_cdeg, a);
    for (size_t f = 0; f < kFiringsPerBlock; ++f) {
      Firing& out_f = out[n++];
      out_f.azimuth_cdeg = f == 0 ? a : static_cast<uint16_t>((a + step / 2u) % kAzimuthFull);
      out_f.distance = b.distance[f];
      out_f.reflectivity = b.reflectivity[f];
    }
  }
  return n;
}

size_t firing_points(const Firing& firing, Mount mount, LidarPoint (&out)[kLasers]) {
  const float a = static_cast<float>(firing.azimuth_cdeg) * kRadPerCdeg;
  const float cos_a = std::cos(a), sin_a = std::sin(a);
  // V: (cos w cos a, -cos w sin a, sin w); inverted mount: S = (x, -y, -z) of V.
  const float y_sign = mount == Mount::kUpright ? -1.0f : 1.0f;
  const float z_sign = mount == Mount::kUpright ? 1.0f : -1.0f;
  const uint16_t azimuth_s = sensor_azimuth_of(firing.azimuth_cdeg, mount);  // an involution
  size_t n = 0;
  for (uint8_t l = 0; l < kLasers; ++l) {
    const uint16_t d = firing.distance[l];
    if (d == 0) continue;
    const float r = static_cast<float>(d) * kDistanceUnitM;
    LidarPoint& p = out[n++];
    p.x = r * kCosElevation[l] * cos_a;
    p.y = y_sign * r * kCosElevation[l] * sin_a;
    p.z = z_sign * r * kSinElevation[l];
    p.ring = ring_of(l, mount);
    p.reserved = 0;
    p.azimuth_cdeg = azimuth_s;
  }
  return n;
}

LidarPoint to_point(uint8_t laser, uint16_t azimuth_cdeg, uint16_t distance_2mm, Mount mount) {
  uint16_t distance[kLasers] = {};
  uint8_t reflectivity[kLasers] = {};
  LidarPoint points[kLasers];
  laser = static_cast<uint8_t>(laser % kLasers);
  distance[laser] = distance_2mm;
  const Firing f{static_cast<uint16_t>(azimuth_cdeg % kAzimuthFull), distance, reflectivity};
  return firing_points(f, mount, points) == 1 ? points[0] : LidarPoint{};
}

uint8_t laser_of_ring(uint8_t ring, Mount mount) {
  const int elevation_s = -15 + 2 * (ring % kLasers);
  const int w = mount == Mount::kUpright ? elevation_s : -elevation_s;
  return static_cast<uint8_t>(w > 0 ? w : w + 15);  // odd ids look up, even ids down (kElevationDeg)
}

uint16_t sensor_azimuth_of(uint16_t azimuth_s_cdeg, Mount mount) {
  const uint16_t a = static_cast<uint16_t>(azimuth_s_cdeg % kAzimuthFull);
  return mount == Mount::kInverted ? a : static_cast<uint16_t>((kAzimuthFull - a) % kAzimuthFull);
}

uint16_t distance_units(float range_m) {
  if (!(range_m >= 0.0f)) return 0;  // also NaN
  const float units = range_m / kDistanceUnitM + 0.5f;
  if (!(units < 65536.0f)) return 0;
  return static_cast<uint16_t>(units);
}

}  // namespace muitare::sensor::vlp16
