// The paper's calibration results (section 3): the truth the simulated sensors carry and the
// reproduction recovers (header only; the paper layer's data, below the report in paper.hpp).
// Units as printed: magnetometer k in LSB per H_e (the Earth field's magnitude), b in LSB;
// accelerometer Table 3 maps raw LSB to the normalised A^b of Table 2's signs (g units);
// gyroscope eq. 17 maps raw LSB to deg/s.
#pragma once

#include "azimuth/core/models/sensor_models.hpp"
#include "azimuth/sim/simulator.hpp"

namespace azimuth::paper {

/// Table 1 as printed [deg]. Its rows are not exact unit vectors (the cosines of the z row
/// square-sum to 0.9976), so the model normalises each row: the simulated truth's angles differ
/// from the printed ones by up to 1.9 deg for the angles near 0 (<z_m z_b: 3.07 -> 1.16).
inline Mat3<double> table1AnglesDeg() {
  Mat3<double> a;
  a << 0.0640, 89.8353, 89.4179,  //
      88.8302, 1.9147, 91.5156,   //
      90.8175, 90.8175, 3.0661;
  return a;
}

/// Table 1 and the k_m, b_m values below it.
inline MagErrorModel<double> magnetometer() {
  MagErrorModel<double> m;
  m.C = MagErrorModel<double>::directionsFromAngles(table1AnglesDeg() * (kPi<double> / 180.0));
  m.k = Vec3<double>(1751.15, 1720.05, 1717.16);
  m.b = Vec3<double>(61.93, -114.52, -183.77);
  return m;
}

/// Table 3: A^b = A raw + A0 (eq. 8), A^b in g with Table 2's signs.
inline LinearSensorModel<double> accelerometerTable3() {
  LinearSensorModel<double> a;
  a.M << -0.0001773, 0.0000016, 0.0000016,  //
      0.0000037, -0.0001800, -0.0000007,    //
      0.0000036, -0.0000004, 0.0001801;
  a.o << -0.0155254, 0.0227611, -0.0048272;
  return a;
}

/// Eq. 17: K is printed 4x3 with column j = (k_j1, k_j2, k_j3, k_j0) of output axis j (eq. 14),
/// so w_b[deg/s] = M raw + o with M(j, :) = column j's first three entries, o(j) = its last.
inline LinearSensorModel<double> gyroscopeEq17() {
  Eigen::Matrix<double, 4, 3> K;
  K << -0.1243681, -0.0012937, -0.0033316,  //
      0.0003576, 0.1237108, 0.0009321,      //
      0.0003312, -0.0001178, -0.1243840,    //
      -2.3843363, 2.3942377, -2.1203979;
  LinearSensorModel<double> g;
  g.M = K.topRows<3>().transpose();
  g.o = K.row(3).transpose();
  return g;
}

/// Table 3 in SI: f_b [m/s^2] = diag(1, -1, -1) g A^b (Table 2's A^b reads +1 g on the y and z
/// axes pointing down; the specific force reads +g on the axis pointing up).
inline LinearSensorModel<double> accelerometerSi(double g = kStandardGravity<double>) {
  const LinearSensorModel<double> a = accelerometerTable3();
  const Mat3<double> s = Vec3<double>(g, -g, -g).asDiagonal();
  return {s * a.M, s * a.o};
}

/// Eq. 17 in SI: w_b [rad/s].
inline LinearSensorModel<double> gyroscopeSi() {
  const LinearSensorModel<double> g = gyroscopeEq17();
  return {deg2rad(1.0) * g.M, deg2rad(1.0) * g.o};
}

/// The paper's sensors for the simulator, with k_m rescaled from LSB per H_e to LSB per uT of
/// `field`.
inline sim::SensorConfig sensors(const sim::EarthField& field = {}) {
  sim::SensorConfig s;
  s.mag = magnetometer();
  s.mag.k /= field.magnitude_uT;  // LSB per H_e -> LSB per uT
  s.acc = accelerometerSi();
  s.gyr = gyroscopeSi();
  return s;
}

}  // namespace azimuth::paper
