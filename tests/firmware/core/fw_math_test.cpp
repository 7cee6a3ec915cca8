// The hand-written float maths against libm, within the bounds fw_math.hpp states.
#include "firmware/core/fw_math.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace muitare::firmware {
namespace {

TEST(FwMath, SinCosWithinTwoMicroradiansOfLibm) {
  double worst = 0;
  for (int i = -200000; i <= 200000; ++i) {
    const float a = static_cast<float>(i) * 1e-4f;  // -20 .. 20 rad
    float s, c;
    fmath::sincos(a, s, c);
    worst = std::fmax(worst, std::fabs(s - std::sin(static_cast<double>(a))));
    worst = std::fmax(worst, std::fabs(c - std::cos(static_cast<double>(a))));
  }
  EXPECT_LT(worst, 2e-6);
}

TEST(FwMath, Atan2WithinTenMicroradians) {
  double worst = 0;
  for (int i = 0; i < 3600; ++i) {
    const double a = -M_PI + 2 * M_PI * i / 3600.0;
    for (float r : {1e-3f, 1.0f, 1e3f}) {
      const float y = r * static_cast<float>(std::sin(a)), x = r * static_cast<float>(std::cos(a));
      worst = std::fmax(worst, std::fabs(std::remainder(fmath::atan2(y, x) - std::atan2(y, x), 2 * M_PI)));
    }
  }
  EXPECT_LT(worst, 1e-5);
  EXPECT_EQ(fmath::atan2(0, 0), 0.0f);
}

TEST(FwMath, WrapPi) {
  for (float a : {-100.0f, -7.0f, -3.2f, 0.0f, 3.1f, 3.2f, 7.0f, 100.0f}) {
    const float w = fmath::wrap_pi(a);
    EXPECT_GE(w, -fmath::kPi);
    EXPECT_LT(w, fmath::kPi);
    EXPECT_NEAR(std::remainder(w - a, 2 * M_PI), 0.0, 1e-5);
  }
}

}  // namespace
}  // namespace muitare::firmware
