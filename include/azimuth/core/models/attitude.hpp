// Attitude from vectors: tilt from the accelerometer (eqs. 9-10), tilt-compensated magnetic
// heading (eqs. 1-2) and the heading error caused by tilt errors (eq. 5).
//
// Inputs are body-frame vectors in SI units (specific force f_b [m/s^2] as an accelerometer
// measures it: +g on the axis pointing up at rest; magnetic field m_b in any unit, uT in this
// library). The navigation frame is NED (see docs/conventions.md). The paper's normalised
// accelerometer reading of Table 2 is A^b = diag(1, -1, -1) f_b / g.
#pragma once

#include "azimuth/core/math/euler.hpp"

namespace azimuth {

template <typename T>
struct Tilt {
  T pitch{0};  ///< theta [rad], [-pi/2, pi/2]
  T roll{0};   ///< phi [rad], (-pi, pi]
};

/// Eqs. 9-10 in four-quadrant form: pitch = atan2(A_x, sqrt(A_y^2 + A_z^2)),
/// roll = atan2(A_y, A_z), with A = (f_x, -f_y, -f_z) (Table 2 signs). The magnitude of f_b
/// does not matter (eq. 11). At pitch +-90 deg (f_y = f_z = 0) roll is atan2(0, 0) = 0.
template <typename T>
Tilt<T> tiltFromAccel(const Vec3<T>& f_b) {
  Tilt<T> t;
  t.pitch = std::atan2(f_b.x(), std::sqrt(f_b.y() * f_b.y() + f_b.z() * f_b.z()));
  t.roll = std::atan2(-f_b.y(), -f_b.z());
  return t;
}

/// Eq. 1: the field in the local horizontal frame l (x_l: horizontal projection of x_b, z_l
/// down), h_l = Ry(pitch) Rx(roll) h_b. Returns all three components (eq. 1 gives x and y).
template <typename T>
Vec3<T> levelField(const Vec3<T>& h_b, T pitch, T roll) {
  const T cth = std::cos(pitch), sth = std::sin(pitch);
  const T cph = std::cos(roll), sph = std::sin(roll);
  return Vec3<T>(h_b.x() * cth + h_b.y() * sth * sph + h_b.z() * sth * cph,
                 h_b.y() * cph - h_b.z() * sph,
                 -h_b.x() * sth + h_b.y() * cth * sph + h_b.z() * cth * cph);
}

/// Eq. 2: magnetic heading [rad] in [0, 2 pi), clockwise from magnetic north, from the
/// level-frame components: psi = atan2(-h_y^l, h_x^l) wrapped. This four-quadrant form equals
/// the five cases of eq. 2 (a test checks it against them).
template <typename T>
T headingFromLevelField(const Vec3<T>& h_l) {
  return wrapTwoPi(std::atan2(-h_l.y(), h_l.x()));
}

/// Eqs. 1-2: tilt-compensated magnetic heading [rad] in [0, 2 pi).
template <typename T>
T magneticHeading(const Vec3<T>& h_b, T pitch, T roll) {
  return headingFromLevelField(levelField(h_b, pitch, roll));
}

/// Eq. 5, first-order heading error [rad] caused by pitch and roll errors d_pitch, d_roll
/// [rad] when the heading is computed with eqs. 1-2. General form: the exact derivatives of
/// eqs. 1-2 at the given attitude (yaw, pitch, roll) [rad] and magnetic inclination `dip`
/// [rad] (positive when the field points down, northern hemisphere). At level attitude it
/// reduces to
///   d_psi = tan(dip) (d_roll cos(psi) - d_pitch sin(psi)).
/// The paper's printed eq. 5, -tan(dip)(d_theta cos(psi) + d_phi sin(psi)), is this expression
/// with psi counted from the east axis (psi_paper = psi - 90 deg); see docs/conventions.md.
template <typename T>
T headingErrorFromTilt(T yaw, T pitch, T roll, T dip, T d_pitch, T d_roll) {
  // Body-frame field of unit horizontal strength: h_n = (1, 0, tan dip) rotated into b.
  const Quaternion<T> q_nb = quatFromEuler(yaw, pitch, roll);
  const Vec3<T> h_b = q_nb.conjugate().rotate(Vec3<T>(T(1), T(0), std::tan(dip)));
  const T cth = std::cos(pitch), sth = std::sin(pitch);
  const T cph = std::cos(roll), sph = std::sin(roll);
  const Vec3<T> h_l = levelField(h_b, pitch, roll);
  // Partial derivatives of eq. 1.
  const T dhx_dth = -h_b.x() * sth + h_b.y() * cth * sph + h_b.z() * cth * cph;
  const T dhx_dph = h_b.y() * sth * cph - h_b.z() * sth * sph;
  const T dhy_dph = -h_b.y() * sph - h_b.z() * cph;
  // psi = atan2(-h_y, h_x): d psi = (h_y dh_x - h_x dh_y) / (h_x^2 + h_y^2).
  const T den = h_l.x() * h_l.x() + h_l.y() * h_l.y();
  const T dpsi_dth = h_l.y() * dhx_dth / den;
  const T dpsi_dph = (h_l.y() * dhx_dph - h_l.x() * dhy_dph) / den;
  return dpsi_dth * d_pitch + dpsi_dph * d_roll;
}

/// Eq. 5 at level attitude in this library's conventions (see headingErrorFromTilt).
template <typename T>
T headingErrorFromTiltLevel(T yaw, T dip, T d_pitch, T d_roll) {
  return std::tan(dip) * (d_roll * std::cos(yaw) - d_pitch * std::sin(yaw));
}

/// A field whose horizontal part (in the level frame) is below this fraction of its norm has no
/// usable azimuth (within 1.1 deg of the vertical): every filter leaves its heading alone then.
template <typename T>
constexpr T kMinHorizontalFieldRatio = T(0.02);

/// Attitude q_nb (NED) from one accelerometer and one magnetometer sample, the paper's way:
/// tilt by eqs. 9-10, heading by eqs. 1-2 plus the declination [rad, east positive], then eq. 27.
/// Returns false (and leaves q untouched) when f_b is zero or the field has no horizontal
/// component (|h_l,xy| < min_horizontal_ratio |h|).
template <typename T>
bool attitudeFromAccMag(const Vec3<T>& f_b, const Vec3<T>& h_b, T declination, Quaternion<T>& q_nb,
                        T min_horizontal_ratio = kMinHorizontalFieldRatio<T>) {
  if (!(f_b.squaredNorm() > T(0)) || !(h_b.squaredNorm() > T(0))) return false;
  const Tilt<T> tilt = tiltFromAccel(f_b);
  const Vec3<T> h_l = levelField(h_b, tilt.pitch, tilt.roll);
  const T h_horizontal = std::sqrt(h_l.x() * h_l.x() + h_l.y() * h_l.y());
  if (!(h_horizontal > min_horizontal_ratio * h_b.norm())) return false;
  const T yaw = wrapPi(headingFromLevelField(h_l) + declination);
  q_nb = quatFromEuler(yaw, tilt.pitch, tilt.roll);
  return true;
}

}  // namespace azimuth
