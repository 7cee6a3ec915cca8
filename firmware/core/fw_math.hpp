// Float maths the core needs, written out so host and MCU give bit-identical results (glibc's and
// newlib's libm differ in the last bits; sqrt is IEEE-exact on both, so it is the only builtin used).
// Accuracy: sin/cos abs error < 2e-7 on [-pi, pi] before reduction error; atan2 abs error < 1e-5 rad.
#pragma once

#include <cstdint>
#include <cstring>

namespace muitare::firmware::fmath {

inline constexpr float kPi = 3.14159265358979f;
inline constexpr float kTwoPi = 6.28318530717959f;
inline constexpr float kHalfPi = 1.57079632679490f;

inline bool is_finite(float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  return (bits & 0x7F800000u) != 0x7F800000u;
}

inline float abs(float v) { return v < 0.0f ? -v : v; }
inline float min(float a, float b) { return a < b ? a : b; }
inline float max(float a, float b) { return a > b ? a : b; }
inline float clamp(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }
inline float sqrt(float v) { return __builtin_sqrtf(v > 0.0f ? v : 0.0f); }

// Wraps an angle into [-pi, pi). Valid for |a| < about 1e5 rad.
inline float wrap_pi(float a) {
  if (a >= -kPi && a < kPi) return a;
  const float turns = a * (1.0f / kTwoPi);
  int32_t k = static_cast<int32_t>(turns);
  if (turns < static_cast<float>(k)) --k;
  a -= static_cast<float>(k) * kTwoPi;  // now in [0, 2pi) up to rounding
  if (a >= kPi) a -= kTwoPi;
  if (a < -kPi) a += kTwoPi;
  return a;
}

// Sine and cosine by reduction to [-pi/4, pi/4] and minimax-style Taylor polynomials.
inline void sincos(float a, float& s, float& c) {
  a = wrap_pi(a);
  // quadrant q: a = q * pi/2 + r, |r| <= pi/4
  const float qf = a * (2.0f / kPi);
  int32_t q = static_cast<int32_t>(qf >= 0.0f ? qf + 0.5f : qf - 0.5f);
  const float r = a - static_cast<float>(q) * kHalfPi;
  const float r2 = r * r;
  const float sr = r * (1.0f + r2 * (-1.0f / 6 + r2 * (1.0f / 120 + r2 * (-1.0f / 5040 + r2 * (1.0f / 362880)))));
  const float cr = 1.0f + r2 * (-0.5f + r2 * (1.0f / 24 + r2 * (-1.0f / 720 + r2 * (1.0f / 40320))));
  switch (q & 3) {
    case 0: s = sr; c = cr; break;
    case 1: s = cr; c = -sr; break;
    case 2: s = -sr; c = -cr; break;
    default: s = -cr; c = sr; break;
  }
}
inline float sin(float a) { float s, c; sincos(a, s, c); return s; }
inline float cos(float a) { float s, c; sincos(a, s, c); return c; }

// atan on [-1, 1] (polynomial fit, abs error < 1e-5), extended to atan2 by octant.
inline float atan_unit(float t) {
  const float t2 = t * t;
  return t * (0.99997726f + t2 * (-0.33262347f + t2 * (0.19354346f + t2 * (-0.11643287f + t2 * (0.05265332f + t2 * -0.01172120f)))));
}
inline float atan2(float y, float x) {
  const float ax = abs(x), ay = abs(y);
  if (ax == 0.0f && ay == 0.0f) return 0.0f;
  float a = ay <= ax ? atan_unit(ay / ax) : kHalfPi - atan_unit(ax / ay);
  if (x < 0.0f) a = kPi - a;
  return y < 0.0f ? -a : a;
}

// Rounds to the nearest integer, halves away from zero, for |v| < 2^30.
inline int32_t round_to_int(float v) {
  return static_cast<int32_t>(v >= 0.0f ? v + 0.5f : v - 0.5f);
}

}  // namespace muitare::firmware::fmath
