// Euler angles, ZYX (aerospace) sequence: q_nb = q_z(yaw) * q_y(pitch) * q_x(roll), i.e.
// R(q_nb) = Rz(yaw) Ry(pitch) Rx(roll). In NED: yaw psi clockwise from north seen from above,
// pitch theta nose up positive, roll phi right wing down positive. All angles in rad.
#pragma once

#include <limits>

#include "azimuth/core/math/quaternion.hpp"

namespace azimuth {

template <typename T>
struct EulerZYX {
  T yaw{0};    ///< psi [rad], (-pi, pi]
  T pitch{0};  ///< theta [rad], [-pi/2, pi/2]
  T roll{0};   ///< phi [rad], (-pi, pi]
};

/// Eq. 27: quaternion from Euler angles (paper scalar last, here scalar first).
template <typename T>
Quaternion<T> quatFromEuler(T yaw, T pitch, T roll) {
  const T cp = std::cos(T(0.5) * roll), sp = std::sin(T(0.5) * roll);
  const T ct = std::cos(T(0.5) * pitch), st = std::sin(T(0.5) * pitch);
  const T cy = std::cos(T(0.5) * yaw), sy = std::sin(T(0.5) * yaw);
  return Quaternion<T>(cp * ct * cy + sp * st * sy,   // q4 of eq. 27
                       sp * ct * cy - cp * st * sy,   // q1
                       cp * st * cy + sp * ct * sy,   // q2
                       cp * ct * sy - sp * st * cy);  // q3
}
template <typename T>
Quaternion<T> quatFromEuler(const EulerZYX<T>& e) {
  return quatFromEuler(e.yaw, e.pitch, e.roll);
}

/// Eq. 30 with its typos corrected (q3^3 -> q3^2, q1^3 -> q1^2):
///   yaw   = atan2(2 (w z + x y), 1 - 2 (y^2 + z^2))
///   pitch = asin (2 (w y - x z))
///   roll  = atan2(2 (w x + y z), 1 - 2 (x^2 + y^2))
/// Pitch is computed as atan2(sin, cos) with cos taken from the roll terms, which is accurate
/// up to the pole and never needs clamping. At gimbal lock (cos pitch below ~100 eps) only
/// yaw - roll (pitch +90 deg) or yaw + roll (pitch -90 deg) is defined: roll is then set to 0
/// and yaw = 2 atan2(z, w) carries the whole rotation about the vertical. The result is never
/// NaN for a finite nonzero q; q and -q give the same angles.
template <typename T>
EulerZYX<T> eulerFromQuat(const Quaternion<T>& q_in) {
  const Quaternion<T> q = q_in.normalized();
  const T sin_pitch = T(2) * (q.w * q.y - q.x * q.z);
  const T rs = T(2) * (q.w * q.x + q.y * q.z);         // cos(pitch) sin(roll)
  const T rc = T(1) - T(2) * (q.x * q.x + q.y * q.y);  // cos(pitch) cos(roll)
  const T cos_pitch = std::sqrt(rs * rs + rc * rc);
  EulerZYX<T> e;
  e.pitch = std::atan2(sin_pitch, cos_pitch);
  if (cos_pitch < T(100) * std::numeric_limits<T>::epsilon()) {
    e.roll = T(0);
    e.yaw = wrapPi(T(2) * std::atan2(q.z, q.w));
  } else {
    e.roll = std::atan2(rs, rc);
    e.yaw = std::atan2(T(2) * (q.w * q.z + q.x * q.y), T(1) - T(2) * (q.y * q.y + q.z * q.z));
  }
  return e;
}

/// Jacobian of eq. 27, d q(w,x,y,z) / d (yaw, pitch, roll), 4x3.
template <typename T>
Eigen::Matrix<T, 4, 3> quatFromEulerJacobian(T yaw, T pitch, T roll) {
  const T cp = std::cos(T(0.5) * roll), sp = std::sin(T(0.5) * roll);
  const T ct = std::cos(T(0.5) * pitch), st = std::sin(T(0.5) * pitch);
  const T cy = std::cos(T(0.5) * yaw), sy = std::sin(T(0.5) * yaw);
  Eigen::Matrix<T, 4, 3> j;
  // Columns: d/dyaw, d/dpitch, d/droll; d(cos(a/2))/da = -sin(a/2)/2, d(sin(a/2))/da = cos(a/2)/2.
  j.col(0) << -cp * ct * sy + sp * st * cy, -sp * ct * sy - cp * st * cy,
      -cp * st * sy + sp * ct * cy, cp * ct * cy + sp * st * sy;
  j.col(1) << -cp * st * cy + sp * ct * sy, -sp * st * cy - cp * ct * sy,
      cp * ct * cy - sp * st * sy, -cp * st * sy - sp * ct * cy;
  j.col(2) << -sp * ct * cy + cp * st * sy, cp * ct * cy + sp * st * sy,
      -sp * st * cy + cp * ct * sy, -sp * ct * sy - cp * st * cy;
  return T(0.5) * j;
}

}  // namespace azimuth
