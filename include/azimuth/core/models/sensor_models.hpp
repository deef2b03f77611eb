// Sensor error models, apply side (heap-free): raw readings [LSB] to calibrated body-frame
// vectors, and the forward direction (truth -> raw) used by the simulator and the fits.
//
// Magnetometer, eqs. 6-7 (three single-axis sensors or one tri-axis chip):
//   raw = diag(k) C h_b + b                        (eq. 6, noise omitted)
//   h_b = C^-1 diag(k)^-1 (raw - b)                (eq. 7)
// k [LSB per field unit]: per-axis sensitivity; C: row i = the unit direction of sensing axis i in
// the body frame (its entries are the direction cosines cos<(i_m, j_b) of Table 1); b [LSB]: bias
// (offset + hard iron). Order: subtract b, divide by k, undo C.
// Eq. 6 as extracted lacks C's third row and writes the bias vector as (h_x^m, h_y^m, h_z^b):
// it is (b_x^m, b_y^m, b_z^m).
//
// Accelerometer (eq. 8) and gyroscope (eq. 12): out = M raw + o, M = misalignment * diag(1/S),
// o = -M O (O the zero offsets). The extraction garbles both: eq. 8's diagonal is
// diag(1/A_S_x, 1/A_S_y, 1/A_S_z) and its vector (A_x - A_O_x, ...); eq. 12's diagonal is
// diag(1/G_S_x, 1/G_S_y, 1/G_S_z) and "G_zM" is the misalignment matrix G_M. The paper's
// coefficient tables (Table 3, eq. 17) give M and o in its own units; see docs/calibration.md for
// the map to SI (accelerometer in m/s^2 specific force, gyroscope in rad/s).
#pragma once

#include <Eigen/LU>

#include "azimuth/core/math/types.hpp"

namespace azimuth {

template <typename T>
struct MagErrorModel {
  Vec3<T> k = Vec3<T>::Ones();      ///< sensitivity per axis [LSB per field unit]
  Mat3<T> C = Mat3<T>::Identity();  ///< rows: unit sensing directions in the body frame
  Vec3<T> b = Vec3<T>::Zero();      ///< bias [LSB]

  /// Eq. 6: raw output for the body-frame field h_b (noise-free, not quantised).
  Vec3<T> raw(const Vec3<T>& h_b) const { return k.asDiagonal() * (C * h_b) + b; }
  /// The matrix of eq. 7: h_b = correction() (raw - b).
  Mat3<T> correction() const { return C.inverse() * Vec3<T>(k.cwiseInverse()).asDiagonal(); }
  /// Eq. 7: calibrated body-frame field [field unit].
  Vec3<T> apply(const Vec3<T>& raw_lsb) const { return correction() * (raw_lsb - b); }
  /// Angles between sensing axis i and body axis j [rad] (Table 1): acos(C(i, j)).
  Mat3<T> axisAngles() const {
    Mat3<T> a;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) a(i, j) = std::acos(std::max(T(-1), std::min(T(1), C(i, j))));
    return a;
  }
  /// C from the angles of Table 1 [rad]; each row is normalised (printed angles are rounded).
  static Mat3<T> directionsFromAngles(const Mat3<T>& angles) {
    Mat3<T> c;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) c(i, j) = std::cos(angles(i, j));
      c.row(i).normalize();
    }
    return c;
  }
};

/// A general linear model out = M raw + o, with its inverse applied by a precomputed matrix.
/// Used for the accelerometer (eq. 8, out = f_b [m/s^2]), the gyroscope (eq. 12, out = w_b
/// [rad/s]) and the magnetometer after a fit (out = h_b: M = correction(), o = -M b).
template <typename T>
struct LinearSensorModel {
  Mat3<T> M = Mat3<T>::Identity();
  Vec3<T> o = Vec3<T>::Zero();

  Vec3<T> apply(const Vec3<T>& raw_lsb) const { return M * raw_lsb + o; }
  /// The raw reading that produces `out` (the simulator's direction).
  Vec3<T> raw(const Vec3<T>& out) const { return M.inverse() * (out - o); }
};

/// The magnetometer model as a LinearSensorModel (apply side only).
template <typename T>
LinearSensorModel<T> toLinear(const MagErrorModel<T>& m) {
  LinearSensorModel<T> l;
  l.M = m.correction();
  l.o = -l.M * m.b;
  return l;
}

}  // namespace azimuth

namespace azimuth {

/// The calibration applied before fusion: each model present maps raw [LSB] to SI.
template <typename T>
struct SensorCalibration {
  bool has_gyr = false, has_acc = false, has_mag = false;
  LinearSensorModel<T> gyr, acc, mag;  ///< w_b [rad/s], f_b [m/s^2], h_b [uT, or any unit]
  /// The magnetometer model's output unit is not uT but arbitrary (a calibration fitted without
  /// the field's strength: |h| = 1 in Earth-field units); only directions and ratios are
  /// meaningful.
  bool mag_unit_any = false;
  /// Mounting: how each sensor's axes lie in the body frame, v_b = R_bs v_s (R_bs a rotation),
  /// applied after the models, which are fitted in the sensor's own axes. Only when has_mount;
  /// identity otherwise. A signed permutation (--mag-axes y,x,-z) moves the numbers exactly.
  bool has_mount = false;
  Mat3<T> gyr_mount = Mat3<T>::Identity(), acc_mount = Mat3<T>::Identity(),
          mag_mount = Mat3<T>::Identity();

  /// Applies the models present, then the mounting (NaN components stay NaN).
  void apply(Vec3<T>& gyr_b, Vec3<T>& acc_b, Vec3<T>& mag_b) const {
    if (has_gyr) gyr_b = gyr.apply(gyr_b);
    if (has_acc) acc_b = acc.apply(acc_b);
    if (has_mag) mag_b = mag.apply(mag_b);
    if (has_mount) {
      gyr_b = gyr_mount * gyr_b;
      acc_b = acc_mount * acc_b;
      mag_b = mag_mount * mag_b;
    }
  }
};

}  // namespace azimuth
