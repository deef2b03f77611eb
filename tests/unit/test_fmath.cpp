// The float elementary functions of the core (fmath.hpp) against the C library in double, over
// the ranges the filters use them on.
#include <gtest/gtest.h>

#include <cmath>

#include "azimuth/core/math/fmath.hpp"
#include "azimuth/core/math/types.hpp"

using namespace azimuth;

TEST(Fmath, SinCosMatchTheLibrary) {
  double worst = 0;
  for (int i = -200000; i <= 200000; ++i) {
    const float x = static_cast<float>(i) * 0.05f;  // +-1e4 rad
    float s, c;
    fmath::sincos(x, s, c);
    worst =
        std::max({worst, std::fabs(s - std::sin(double(x))), std::fabs(c - std::cos(double(x)))});
  }
  EXPECT_LT(worst, 1e-6);  // the argument's own rounding grows with |x|
  float s, c;
  fmath::sincos(2e4f, s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));  // beyond the range: NaN, not garbage
  fmath::sincos(std::nanf(""), s, c);
  EXPECT_TRUE(std::isnan(s));
  double small = 0;
  for (int i = -10000; i <= 10000; ++i) {
    const float x = static_cast<float>(i) * 3.2e-4f;  // +-pi
    float ss, cc;
    fmath::sincos(x, ss, cc);
    small =
        std::max({small, std::fabs(ss - std::sin(double(x))), std::fabs(cc - std::cos(double(x)))});
  }
  EXPECT_LT(small, 1.2e-7);
}

TEST(Fmath, ExpMatchesTheLibrary) {
  double worst = 0;
  for (int i = -87000; i <= 88000; ++i) {
    const float x = static_cast<float>(i) * 1e-3f;
    const double e = std::exp(double(x));
    worst = std::max(worst, std::fabs(fmath::exp(x) - e) / e);
  }
  EXPECT_LT(worst, 2.5e-7);
  EXPECT_EQ(fmath::exp(-100.0f), 0.0f);
  EXPECT_TRUE(std::isinf(fmath::exp(100.0f)));
  EXPECT_TRUE(std::isnan(fmath::exp(std::nanf(""))));
}

TEST(Fmath, TanAndWrapAndAtan2) {
  for (int i = -490; i <= 490; ++i) {
    const float x = static_cast<float>(i) * 3.2e-3f;  // +-1.57
    EXPECT_NEAR(fmath::tan(x), std::tan(double(x)), 2e-7 * (1 + std::pow(std::tan(double(x)), 2)));
  }
  for (double a : {0.0, 3.0, -3.0, 7.0, -7.0, 100.0, -1234.5, 9.9e5})
    EXPECT_NEAR(std::remainder(wrapPiNear(a) - a, 2 * kPi<double>), 0.0, 1e-9) << a;
  EXPECT_TRUE(std::isnan(wrapPiNear(1e7)));
  double worst = 0;
  for (int i = 0; i < 3600; ++i) {
    const double a = deg2rad(0.1 * i - 180.0);
    worst = std::max(worst, std::fabs(wrapPiNear(fastAtan2(std::sin(a), std::cos(a)) - a)));
  }
  EXPECT_LT(worst, 2e-6);
}
