// Elementary functions for the per-sample and set-up paths of the filters (heap-free). Double goes
// to the C library; float has its own small implementations, so that a microcontroller build does
// not pull in libm's range reduction and tables (several kB) and a float filter computes the same
// numbers on the host and on the target. Accuracy for float, measured over the stated ranges in
// tests/unit/test_fmath.cpp: sin, cos 1.2e-7 absolute on |x| <= pi and 1e-6 on |x| <= 1e4; exp
// 2.5e-7 relative on [-87, 88]; atan2 (types.hpp, fastAtan2) 2e-6 rad.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace azimuth::fmath {

namespace detail {
// Nearest integer of x for |x| < 2^30 (the callers guarantee it).
inline std::int32_t roundToInt(float x) {
  return static_cast<std::int32_t>(x >= 0.0f ? x + 0.5f : x - 0.5f);
}
// sin and cos of r on [-pi/4, pi/4]: Taylor polynomials to r^9 and r^8 (error below 4e-9).
inline void sincosKernel(float r, float& s, float& c) {
  const float r2 = r * r;
  s = r * (1.0f + r2 * (-1.6666667e-1f +
                        r2 * (8.3333333e-3f + r2 * (-1.9841270e-4f + r2 * 2.7557319e-6f))));
  c = 1.0f + r2 * (-0.5f + r2 * (4.1666667e-2f + r2 * (-1.3888889e-3f + r2 * 2.4801587e-5f)));
}
}  // namespace detail

/// Largest |x| the float sin / cos reduce accurately [rad]; beyond, NaN.
constexpr float kMaxTrigArgument = 1e4f;

inline void sincos(double x, double& s, double& c) {
  s = std::sin(x);
  c = std::cos(x);
}
inline void sincos(float x, float& s, float& c) {
  if (!(std::fabs(x) <= kMaxTrigArgument)) {
    s = c = std::numeric_limits<float>::quiet_NaN();
    return;
  }
  // x = k pi/2 + r, pi/2 in three parts (Cody and Waite) whose products with k are exact.
  const std::int32_t k = detail::roundToInt(x * 0.63661977f);
  const float kf = static_cast<float>(k);
  const float r =
      ((x - kf * 1.5703125f) - kf * 4.837512969970703125e-4f) - kf * 7.54978995489188216e-8f;
  float sr, cr;
  detail::sincosKernel(r, sr, cr);
  switch (k & 3) {
    case 0:
      s = sr;
      c = cr;
      break;
    case 1:
      s = cr;
      c = -sr;
      break;
    case 2:
      s = -sr;
      c = -cr;
      break;
    default:
      s = -cr;
      c = sr;
      break;
  }
}
template <typename T>
T sin(T x) {
  T s, c;
  sincos(x, s, c);
  return s;
}
template <typename T>
T cos(T x) {
  T s, c;
  sincos(x, s, c);
  return c;
}
template <typename T>
T tan(T x) {
  T s, c;
  sincos(x, s, c);
  return s / c;
}

inline double exp(double x) {
  return std::exp(x);
}
inline float exp(float x) {
  if (x != x) return x;  // NaN
  if (x > 88.7f) return std::numeric_limits<float>::infinity();
  if (x < -87.3f) return 0.0f;
  // x = k ln2 + r, |r| <= ln2 / 2; exp(r) by its Taylor polynomial to r^7; 2^k from the exponent.
  const std::int32_t k = detail::roundToInt(x * 1.44269504f);
  const float kf = static_cast<float>(k);
  const float r = (x - kf * 0.693145752f) - kf * 1.42860677e-6f;
  const float p =
      1.0f +
      r * (1.0f +
           r * (0.5f + r * (1.6666667e-1f +
                            r * (4.1666667e-2f +
                                 r * (8.3333333e-3f + r * (1.3888889e-3f + r * 1.9841270e-4f))))));
  const std::uint32_t bits = static_cast<std::uint32_t>(k + 127) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

}  // namespace azimuth::fmath
