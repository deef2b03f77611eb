// Hamilton unit quaternions, scalar first. q_nb rotates body-frame vectors into the navigation
// frame: v_n = q_nb * v_b * q_nb^-1 (= R(q_nb) v_b). The paper writes quaternions scalar last
// (eqs. 20, 22: q = [q1 q2 q3 q4], q4 scalar); at every boundary of this library the order is
// (w, x, y, z) = (q4, q1, q2, q3) of the paper.
#pragma once

#include <type_traits>

#include "azimuth/core/math/fmath.hpp"
#include "azimuth/core/math/types.hpp"

namespace azimuth {

template <typename T>
struct Quaternion {
  T w{1}, x{0}, y{0}, z{0};

  constexpr Quaternion() = default;
  constexpr Quaternion(T w_, T x_, T y_, T z_) : w(w_), x(x_), y(y_), z(z_) {}

  static constexpr Quaternion identity() { return Quaternion(T(1), T(0), T(0), T(0)); }
  /// From a (w, x, y, z) vector.
  static Quaternion fromWxyz(const Vec4<T>& v) { return Quaternion(v(0), v(1), v(2), v(3)); }
  /// (w, x, y, z) vector.
  Vec4<T> wxyz() const { return Vec4<T>(w, x, y, z); }
  Vec3<T> vec() const { return Vec3<T>(x, y, z); }

  template <typename U>
  Quaternion<U> cast() const {
    return Quaternion<U>(U(w), U(x), U(y), U(z));
  }

  Quaternion conjugate() const { return Quaternion(w, -x, -y, -z); }
  /// Inverse of a unit quaternion (the conjugate).
  Quaternion inverse() const { return conjugate(); }
  T squaredNorm() const { return w * w + x * x + y * y + z * z; }
  T norm() const { return std::sqrt(squaredNorm()); }
  AZIMUTH_INLINE Quaternion normalized() const {
    const T n = norm();
    return Quaternion(w / n, x / n, y / n, z / n);
  }
  /// normalized() for a quaternion whose squared norm n2 is within kNearUnit of 1 (a product of
  /// unit quaternions, off by rounding): one Newton step for 1 / sqrt(n2), (3 - n2) / 2, whose
  /// error is 3 (n2 - 1)^2 / 8, below the rounding of T; no square root or division. Any other
  /// quaternion is scaled by 1 / sqrt(n2) (normalized() to rounding).
  AZIMUTH_INLINE Quaternion renormalized() const {
    constexpr T kNearUnit = std::is_same<T, float>::value ? T(1e-4) : T(1e-8);
    const T n2 = w * w + x * x + y * y + z * z;
    const T k = std::fabs(n2 - T(1)) < kNearUnit ? T(0.5) * (T(3) - n2) : T(1) / std::sqrt(n2);
    return Quaternion(k * w, k * x, k * y, k * z);
  }
  Quaternion operator-() const { return Quaternion(-w, -x, -y, -z); }
  bool allFinite() const {
    return std::isfinite(w) && std::isfinite(x) && std::isfinite(y) && std::isfinite(z);
  }

  /// Hamilton product (i j = k).
  AZIMUTH_INLINE Quaternion operator*(const Quaternion& r) const {
    return Quaternion(w * r.w - x * r.x - y * r.y - z * r.z, w * r.x + x * r.w + y * r.z - z * r.y,
                      w * r.y - x * r.z + y * r.w + z * r.x, w * r.z + x * r.y - y * r.x + z * r.w);
  }

  /// Rotates a vector: returns q * (0, v) * q^-1 for a unit q.
  AZIMUTH_INLINE Vec3<T> rotate(const Vec3<T>& v) const {
    const Vec3<T> u = vec();
    const Vec3<T> t = T(2) * u.cross(v);
    return v + w * t + u.cross(t);
  }
  Vec3<T> operator*(const Vec3<T>& v) const { return rotate(v); }

  /// Rotation matrix R with R v = rotate(v). The paper's C_n^b of eq. 23 is R(q_nb)^T.
  AZIMUTH_INLINE Mat3<T> toRotationMatrix() const {
    Mat3<T> r;
    const T ww = w * w, xx = x * x, yy = y * y, zz = z * z;
    r << ww + xx - yy - zz, T(2) * (x * y - w * z), T(2) * (x * z + w * y),  //
        T(2) * (x * y + w * z), ww - xx + yy - zz, T(2) * (y * z - w * x),   //
        T(2) * (x * z - w * y), T(2) * (y * z + w * x), ww - xx - yy + zz;
    return r;
  }

  /// From a rotation matrix (Shepperd's method; the result has w >= 0).
  static Quaternion fromRotationMatrix(const Mat3<T>& m) {
    const T tr = m.trace();
    Quaternion q;
    if (tr >= m(0, 0) && tr >= m(1, 1) && tr >= m(2, 2)) {
      const T s = std::sqrt(T(1) + tr) * T(2);
      q = Quaternion(T(0.25) * s, (m(2, 1) - m(1, 2)) / s, (m(0, 2) - m(2, 0)) / s,
                     (m(1, 0) - m(0, 1)) / s);
    } else if (m(0, 0) >= m(1, 1) && m(0, 0) >= m(2, 2)) {
      const T s = std::sqrt(T(1) + m(0, 0) - m(1, 1) - m(2, 2)) * T(2);
      q = Quaternion((m(2, 1) - m(1, 2)) / s, T(0.25) * s, (m(0, 1) + m(1, 0)) / s,
                     (m(0, 2) + m(2, 0)) / s);
    } else if (m(1, 1) >= m(2, 2)) {
      const T s = std::sqrt(T(1) + m(1, 1) - m(0, 0) - m(2, 2)) * T(2);
      q = Quaternion((m(0, 2) - m(2, 0)) / s, (m(0, 1) + m(1, 0)) / s, T(0.25) * s,
                     (m(1, 2) + m(2, 1)) / s);
    } else {
      const T s = std::sqrt(T(1) + m(2, 2) - m(0, 0) - m(1, 1)) * T(2);
      q = Quaternion((m(1, 0) - m(0, 1)) / s, (m(0, 2) + m(2, 0)) / s, (m(1, 2) + m(2, 1)) / s,
                     T(0.25) * s);
    }
    if (q.w < T(0)) q = -q;
    return q.normalized();
  }

  /// Exp(r): rotation by |r| rad about r/|r| (the exponential map of a rotation vector r; the
  /// quaternion exponential of the pure quaternion (0, r / 2)).
  /// The one exponential of the library (so3::exp is this one). Near zero the fourth-order
  /// series of cos(a/2) and sin(a/2)/a, exact to the precision of T below the threshold (the next
  /// terms are below a^6 / 46080); above it fmath's sin and cos (libm for double, its own float
  /// functions, so that no libm trigonometry reaches a microcontroller).
  static Quaternion exp(const Vec3<T>& r) {
    const T a2 = r.squaredNorm();
    constexpr T kSeriesAngle2 = std::is_same<T, float>::value ? T(1e-2) : T(1e-4);
    T c, k;
    if (a2 < kSeriesAngle2) {
      c = T(1) - a2 / T(8) + a2 * a2 / T(384);
      k = T(0.5) - a2 / T(48) + a2 * a2 / T(3840);
    } else {
      const T a = std::sqrt(a2);
      T s;
      fmath::sincos(T(0.5) * a, s, c);
      k = s / a;
    }
    return Quaternion(c, k * r.x(), k * r.y(), k * r.z());
  }
  static Quaternion fromAxisAngle(const Vec3<T>& unit_axis, T angle) {
    return exp(unit_axis * angle);
  }

  /// Rotation vector of the shorter of q and -q (angle in [0, pi]).
  Vec3<T> log() const {
    Quaternion q = w < T(0) ? -*this : *this;
    const T vn = q.vec().norm();
    if (vn < T(1e-6)) return T(2) * q.vec() / q.w;  // angle ~ 2 |v| for small rotations
    return T(2) * std::atan2(vn, q.w) / vn * q.vec();
  }

  /// Angle of the rotation [rad] in [0, pi], the same for q and -q.
  T angle() const { return T(2) * std::atan2(vec().norm(), std::fabs(w)); }
};

/// Matrix of left multiplication: q * p = leftMatrix(q) * p.wxyz().
template <typename T>
Mat4<T> leftMatrix(const Quaternion<T>& q) {
  Mat4<T> m;
  m << q.w, -q.x, -q.y, -q.z,  //
      q.x, q.w, -q.z, q.y,     //
      q.y, q.z, q.w, -q.x,     //
      q.z, -q.y, q.x, q.w;
  return m;
}

/// Matrix of right multiplication: p * q = rightMatrix(q) * p.wxyz().
template <typename T>
Mat4<T> rightMatrix(const Quaternion<T>& q) {
  Mat4<T> m;
  m << q.w, -q.x, -q.y, -q.z,  //
      q.x, q.w, q.z, -q.y,     //
      q.y, -q.z, q.w, q.x,     //
      q.z, q.y, -q.x, q.w;
  return m;
}

/// Xi(q) of eq. 25 (corrected): q * (0, u) = Xi(q) u, a 4x3 matrix. Body-frame perturbation:
/// q * Exp(d) ~ q + Xi(q) d / 2 (Exp(d) = exp of the pure quaternion (0, d / 2), see exp()).
template <typename T>
Eigen::Matrix<T, 4, 3> xiMatrix(const Quaternion<T>& q) {
  Eigen::Matrix<T, 4, 3> m;
  m << -q.x, -q.y, -q.z,  //
      q.w, -q.z, q.y,     //
      q.z, q.w, -q.x,     //
      -q.y, q.x, q.w;
  return m;
}

/// (0, u) * q = psiMatrix(q) u: navigation-frame perturbation, Exp(d) * q ~ q + Psi(q) d / 2.
template <typename T>
Eigen::Matrix<T, 4, 3> psiMatrix(const Quaternion<T>& q) {
  Eigen::Matrix<T, 4, 3> m;
  m << -q.x, -q.y, -q.z,  //
      q.w, q.z, -q.y,     //
      -q.z, q.w, q.x,     //
      q.y, -q.x, q.w;
  return m;
}

/// Shortest-arc rotation taking unit vector a onto unit vector b (b = r * a). For antiparallel
/// vectors it turns by pi about an axis perpendicular to a.
template <typename T>
Quaternion<T> shortestArc(const Vec3<T>& a, const Vec3<T>& b) {
  const T d = a.dot(b);
  if (d < T(-1) + T(1e-7)) {
    Vec3<T> axis = Vec3<T>::UnitX().cross(a);
    if (axis.squaredNorm() < T(1e-6)) axis = Vec3<T>::UnitY().cross(a);
    axis.normalize();
    return Quaternion<T>(T(0), axis.x(), axis.y(), axis.z());
  }
  const Vec3<T> c = a.cross(b);
  return Quaternion<T>(T(1) + d, c.x(), c.y(), c.z()).normalized();
}

}  // namespace azimuth
