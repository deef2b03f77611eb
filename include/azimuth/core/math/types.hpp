// Basic fixed-size types and constants of the heap-free core.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()
#include <cmath>
#include <cstdint>
#include <limits>
#include <new>

/// Forces inlining of the small functions on a filter's per-sample path (GCC, Clang). A build for
/// size (a microcontroller's -Os) defines it as plain `inline` and lets the compiler choose.
#ifndef AZIMUTH_INLINE
#if defined(__GNUC__) || defined(__clang__)
#define AZIMUTH_INLINE inline __attribute__((always_inline))
#else
#define AZIMUTH_INLINE inline
#endif
#endif

namespace azimuth {

/// Returns x to its default-constructed value in place (no temporary to move from: on a
/// microcontroller, one constructor instead of a constructor and a move assignment).
template <typename S>
inline void renew(S& x) {
  x.~S();
  ::new (static_cast<void*>(&x)) S();
}

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Vec4 = Eigen::Matrix<T, 4, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;
template <typename T>
using Mat4 = Eigen::Matrix<T, 4, 4>;

template <typename T>
constexpr T kPi = T(3.141592653589793238462643383279502884L);

template <typename T>
constexpr T deg2rad(T deg) {
  return deg * (kPi<T> / T(180));
}
template <typename T>
constexpr T rad2deg(T rad) {
  return rad * (T(180) / kPi<T>);
}

/// Standard gravity [m/s^2].
template <typename T>
constexpr T kStandardGravity = T(9.80665);

/// True when every component is finite (not NaN, not +-inf).
template <typename Derived>
bool allFinite(const Eigen::MatrixBase<Derived>& m) {
  return m.allFinite();
}

/// Wraps an angle [rad] into [0, 2 pi).
template <typename T>
T wrapTwoPi(T a) {
  const T two_pi = T(2) * kPi<T>;
  a = std::fmod(a, two_pi);
  if (a < T(0)) a += two_pi;
  if (a >= two_pi) a -= two_pi;  // fmod of values just below 0 can round up to 2 pi
  return a;
}

/// Wraps an angle [rad] into (-pi, pi].
template <typename T>
T wrapPi(T a) {
  a = wrapTwoPi(a);
  return a > kPi<T> ? a - T(2) * kPi<T> : a;
}

/// Wraps an angle [rad] into (-pi, pi] without the C library: one step for the differences and
/// sums of two wrapped angles, whole turns removed for anything up to 1e6 rad; NaN beyond.
template <typename T>
AZIMUTH_INLINE T wrapPiNear(T a) {
  if (a > kPi<T>) {
    a -= T(2) * kPi<T>;
  } else if (a <= -kPi<T>) {
    a += T(2) * kPi<T>;
  }
  if (a > kPi<T> || a <= -kPi<T>) {
    if (!(std::fabs(a) < T(1e6))) return std::numeric_limits<T>::quiet_NaN();
    const T turns = a / (T(2) * kPi<T>);
    a -= T(2) * kPi<T> *
         static_cast<T>(static_cast<long>(turns >= T(0) ? turns + T(0.5) : turns - T(0.5)));
    if (a > kPi<T>) a -= T(2) * kPi<T>;
    if (a <= -kPi<T>) a += T(2) * kPi<T>;
  }
  return a;
}

/// atan2(y, x) [rad] to 2e-6 rad without libm: octant reduction and an odd minimax
/// polynomial for atan on [0, 1]. For innovations and detectors, where a few 1e-6 rad are noise;
/// std::atan2 where an angle is output.
template <typename T>
AZIMUTH_INLINE T fastAtan2(T y, T x) {
  const T ax = std::fabs(x), ay = std::fabs(y);
  const T mx = ax > ay ? ax : ay, mn = ax > ay ? ay : ax;
  if (!(mx > T(0))) return T(0);
  const T a = mn / mx;
  const T s = a * a;
  // atan(a) on [0, 1]: an odd degree-11 minimax polynomial, max error 1.7e-6 rad.
  T r = ((((T(-0.0117212) * s + T(0.05265332)) * s - T(0.11643287)) * s + T(0.19354346)) * s -
         T(0.33262347)) *
            s +
        T(0.99997726);
  r *= a;
  if (ay > ax) r = kPi<T> / T(2) - r;
  if (x < T(0)) r = kPi<T> - r;
  return y < T(0) ? -r : r;
}

/// Skew-symmetric (cross-product) matrix: skew(a) * b = a x b. Note the paper's eq. 21 writes
/// the transpose of this matrix (its [w x] = -skew(w)); see docs/conventions.md.
template <typename T>
Mat3<T> skew(const Vec3<T>& a) {
  Mat3<T> s;
  s << T(0), -a.z(), a.y(), a.z(), T(0), -a.x(), -a.y(), a.x(), T(0);
  return s;
}

/// exp(x), recomputed only when x changes: the smoothing gains 1 - exp(-dt / tau) of a filter
/// running at a fixed rate cost one exp per gain instead of one per sample.
template <typename T>
class CachedExp {
 public:
  T operator()(T x);

 private:
  T x_ = std::numeric_limits<T>::quiet_NaN();
  T y_ = T(0);
};

}  // namespace azimuth

#include "azimuth/core/math/fmath.hpp"

namespace azimuth {
template <typename T>
T CachedExp<T>::operator()(T x) {
  if (!(x == x_)) {
    x_ = x;
    y_ = fmath::exp(x);
  }
  return y_;
}
}  // namespace azimuth
