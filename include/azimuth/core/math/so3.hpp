// The tangent space of SO(3) with unit quaternions (heap-free). The side of every perturbation is
// in its name, as in manif and Sophus:
//   lplus(q, d)  = Exp(d) * q   d in the frame q maps into (for q_nb: the navigation frame n)
//   rplus(q, d)  = q * Exp(d)   d in the frame q maps from (for q_nb: the body frame b)
//   lminus(a, b) = Log(a * b^-1)   so that lplus(b, lminus(a, b)) = a
//   rminus(a, b) = Log(b^-1 * a)   so that rplus(b, rminus(a, b)) = a
// Exp(d) is the rotation by |d| rad about d / |d| (d a rotation vector), Log its inverse with the
// angle in [0, pi]. Jacobians: Exp(d + e) ~ Exp(d) Exp(Jr(d) e) ~ Exp(Jl(d) e) Exp(d) for small e,
//   Jr(d) = I - (1 - cos a) / a^2 [d]x + (a - sin a) / a^3 [d]x^2,  Jl(d) = Jr(-d) = Jr(d)^T,
// and their inverses. The default filter (Qkf, parts/attitude_kf.hpp) perturbs, integrates and
// corrects its attitude through these.
#pragma once

#include <type_traits>

#include "azimuth/core/math/fmath.hpp"
#include "azimuth/core/math/quaternion.hpp"

namespace azimuth::so3 {

/// Exp: rotation vector [rad] -> unit quaternion (Quaternion::exp, the library's one exponential).
template <typename T>
AZIMUTH_INLINE Quaternion<T> exp(const Vec3<T>& d) {
  return Quaternion<T>::exp(d);
}

/// Log: unit quaternion -> rotation vector of the shorter of q and -q (angle in [0, pi]).
template <typename T>
Vec3<T> log(const Quaternion<T>& q_in) {
  const Quaternion<T> q = q_in.w < T(0) ? -q_in : q_in;
  const T vn = q.vec().norm();
  // 2 atan2(vn, w) / vn -> 2 / w (1 - vn^2 / (3 w^2)) for small vn.
  if (vn < T(1e-4)) return (T(2) / q.w) * (T(1) - vn * vn / (T(3) * q.w * q.w)) * q.vec();
  return (T(2) * std::atan2(vn, q.w) / vn) * q.vec();
}

template <typename T>
AZIMUTH_INLINE Quaternion<T> lplus(const Quaternion<T>& q, const Vec3<T>& d) {
  return exp(d) * q;
}
template <typename T>
AZIMUTH_INLINE Quaternion<T> rplus(const Quaternion<T>& q, const Vec3<T>& d) {
  return q * exp(d);
}
template <typename T>
Vec3<T> lminus(const Quaternion<T>& a, const Quaternion<T>& b) {
  return log(a * b.conjugate());
}
template <typename T>
Vec3<T> rminus(const Quaternion<T>& a, const Quaternion<T>& b) {
  return log(b.conjugate() * a);
}

/// Right Jacobian of Exp.
template <typename T>
Mat3<T> rightJacobian(const Vec3<T>& d) {
  const T a2 = d.squaredNorm();
  const Mat3<T> K = skew(d);
  T c1, c2;  // (1 - cos a) / a^2, (a - sin a) / a^3
  if (a2 < T(1e-6)) {
    c1 = T(0.5) - a2 / T(24);
    c2 = T(1) / T(6) - a2 / T(120);
  } else {
    const T a = std::sqrt(a2);
    c1 = (T(1) - std::cos(a)) / a2;
    c2 = (a - std::sin(a)) / (a2 * a);
  }
  return Mat3<T>::Identity() - c1 * K + c2 * K * K;
}
/// Left Jacobian of Exp: Jl(d) = Jr(-d).
template <typename T>
Mat3<T> leftJacobian(const Vec3<T>& d) {
  return rightJacobian(Vec3<T>(-d));
}
/// Inverse of the right Jacobian: I + [d]x / 2 + (1 / a^2 - (1 + cos a) / (2 a sin a)) [d]x^2.
template <typename T>
Mat3<T> rightJacobianInverse(const Vec3<T>& d) {
  const T a2 = d.squaredNorm();
  const Mat3<T> K = skew(d);
  T c;
  if (a2 < T(1e-6)) {
    c = T(1) / T(12) + a2 / T(720);
  } else {
    const T a = std::sqrt(a2);
    c = T(1) / a2 - (T(1) + std::cos(a)) / (T(2) * a * std::sin(a));
  }
  return Mat3<T>::Identity() + T(0.5) * K + c * K * K;
}
template <typename T>
Mat3<T> leftJacobianInverse(const Vec3<T>& d) {
  return rightJacobianInverse(Vec3<T>(-d));
}

}  // namespace azimuth::so3
