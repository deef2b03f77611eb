// Basic fixed-size types and constants of the heap-free core.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()
#include <cmath>
#include <cstdint>
#include <limits>

namespace azimuth {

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
  T operator()(T x) {
    if (!(x == x_)) {
      x_ = x;
      y_ = std::exp(x);
    }
    return y_;
  }

 private:
  T x_ = std::numeric_limits<T>::quiet_NaN();
  T y_ = T(0);
};

}  // namespace azimuth
