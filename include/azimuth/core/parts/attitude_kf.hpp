// The error-state Kalman filter of the default filter (heap-free): attitude q_nb and gyro bias b_b.
//
// Error state x = [d (3); e (3)] with q_true = lplus(q, d) = Exp(d) * q (d: a rotation in the
// navigation frame n, NED: d_x, d_y tilt, d_z heading) and b_true = b + e [rad/s, body frame].
// Prediction with the bias-corrected rate w = gyr - b (eqs. 18-26 with a bias): the strapdown
// step q <- rplus(q, w dt) every sample (integrate), and the covariance over an interval of
// samples k (predictCovariance): d' = d - G e + noise, e' = Phi e + noise, with G = sum R(q_k) dt_k
// (the bias error turns into attitude error through the attitude of each sample) and Phi the
// bias's Gauss-Markov decay over the interval:
//   F = [[I, -G], [0, Phi I]],  Q = diag(q_att I, q_bias I).
// Measurements (each linear in x, each with its own noise):
//   tilt     y = (d_x, d_y) + J e + v,                 H = [I_2 0 | J] (J: the lag of the tilt
//            low-pass turns a bias error into the innovation, parts/tilt_measurement.hpp)
//   heading  y = d_z + h_x d_x + h_y d_y + v,          H = [h_x h_y 1 | 0] (the tilt error enters
//            the tilt-compensated azimuth through the field's vertical component, eq. 5)
//   rest     z = u . b_true + v,                       H = [0 | u^T] (three orthogonal u)
// The gain of the tilt update is confined to leave the heading alone (gravity says nothing about
// it), and the bias too when the measurement is not trusted to teach it; the heading update's to
// change nothing but the heading (a magnetometer must not tilt the estimate, nor teach the bias).
// With a gain confined to a set of states the Joseph form (I - K H) P (I - K H)^T + K R K^T,
// exact for any gain, reduces to P' = P - U with U = P H^T S^-1 H P (the optimal reduction)
// everywhere except the entries whose row and column are both confined, which keep their value
// (docs/qkf.md derives it). P is kept in blocks [[A, B], [B^T, C]]: A attitude (symmetric),
// B attitude-bias, C bias (symmetric). The bias is a bounded quantity (Gauss-Markov); its estimate
// is projected into |b_i| <= bound (a constrained Kalman filter's projection).
//
// The updates of one sample are sequential in P; their corrections are gathered in dx and applied
// to q and b once, by commit(). A later update's innovation is taken relative to the corrections
// already gathered (y - H dx), which is what computing it after applying them would give to
// first order.
#pragma once

#include <utility>

#include "azimuth/core/math/so3.hpp"

namespace azimuth::parts {

/// The scalar measurements of one interval as scalarUpdate received them (y relative to the state
/// predicted for the interval, before its corrections): what the offline smoother re-solves.
template <typename T>
struct KfMeasurementLog {
  static constexpr int kMax = 8;
  int n = 0;
  T h[kMax][6];
  T y[kMax], r[kMax];
};

template <typename T>
struct AttitudeKf {
  Quaternion<T> q_nb = Quaternion<T>::identity();
  Vec3<T> bias_b = Vec3<T>::Zero();  ///< [rad/s]
  Mat3<T> A = Mat3<T>::Zero(), B = Mat3<T>::Zero(), C = Mat3<T>::Zero();
  Vec3<T> dx_att = Vec3<T>::Zero(), dx_bias = Vec3<T>::Zero();  ///< corrections not yet applied
  T tilt_nis = T(0), heading_nis = T(0);  ///< y^T S^-1 y of the last tilt and heading updates
  T last_y = T(0), last_s = T(0);         ///< innovation and its variance of the last scalar update
  KfMeasurementLog<T>* log = nullptr;     ///< set: every scalar update is logged there

  /// Starts at q with attitude variances (tilt, tilt, heading) [rad^2] and bias variance
  /// [rad^2/s^2].
  void reset(const Quaternion<T>& q, T tilt_var, T heading_var, T bias_var,
             const Vec3<T>& bias = Vec3<T>::Zero()) {
    q_nb = q;
    bias_b = bias;
    A = Vec3<T>(tilt_var, tilt_var, heading_var).asDiagonal();
    B.setZero();
    C = Mat3<T>::Identity() * bias_var;
    dx_att.setZero();
    dx_bias.setZero();
  }

  /// Strapdown step with the bias-corrected rate w_b [rad/s] over dt [s]. Returns R(q) after it.
  AZIMUTH_INLINE Mat3<T> integrate(const Vec3<T>& w_b, T dt) {
    q_nb = so3::rplus(q_nb, Vec3<T>(w_b * dt)).renormalized();
    return q_nb.toRotationMatrix();
  }

  /// Covariance prediction over an interval: G = sum R dt [s], q_att [rad^2] the attitude noise
  /// of the interval (isotropic), phi the bias's decay and q_bias [rad^2/s^2] its noise over it.
  /// The bias estimate decays with phi too.
  AZIMUTH_INLINE void predictCovariance(const Mat3<T>& G, T q_att, T phi, T q_bias) {
    bias_b *= phi;
    // Bpre = B - G C; A' = A - (G B^T + Bpre G^T) (= A - G B^T - B G^T + G C G^T);
    // B' = phi Bpre; C' = phi^2 C + q_bias I.
    const Mat3<T> Bpre = B - G * C;
    const Mat3<T> M = G * B.transpose() + Bpre * G.transpose();
    // M is symmetric in exact arithmetic; its two halves are averaged.
    A(0, 0) -= M(0, 0) - q_att;
    A(1, 1) -= M(1, 1) - q_att;
    A(2, 2) -= M(2, 2) - q_att;
    A(0, 1) = A(1, 0) = A(0, 1) - T(0.5) * (M(0, 1) + M(1, 0));
    A(0, 2) = A(2, 0) = A(0, 2) - T(0.5) * (M(0, 2) + M(2, 0));
    A(1, 2) = A(2, 1) = A(1, 2) - T(0.5) * (M(1, 2) + M(2, 1));
    B = phi * Bpre;
    C *= phi * phi;
    C(0, 0) += q_bias;
    C(1, 1) += q_bias;
    C(2, 2) += q_bias;
  }

  /// Adds v [rad^2] to the attitude variance about every axis (a gap, a saturated gyro).
  void addAttitudeVariance(T v) {
    A(0, 0) += v;
    A(1, 1) += v;
    A(2, 2) += v;
  }
  /// Limits each attitude variance to v [rad^2] (beyond pi^2 an angle is simply unknown). Only the
  /// growth is limited: P = P_prev + diag(added) >= 0 stays a covariance.
  void capAttitudeVariance(T v) {
    for (int i = 0; i < 3; ++i)
      if (A(i, i) > v) {
        // Scale row and column i so that the diagonal is v (a congruence: P stays PSD).
        const T k = std::sqrt(v / A(i, i));
        A.row(i) *= k;
        A.col(i) *= k;
        B.row(i) *= k;
      }
  }
  /// Forgets the tilt: variance v [rad^2] about the horizontal axes, no correlations.
  void resetTilt(T v) {
    for (int i = 0; i < 2; ++i) {
      A.row(i).setZero();
      A.col(i).setZero();
      B.row(i).setZero();
      A(i, i) = v;
    }
  }
  /// Forgets the heading: variance v [rad^2] about the vertical, no correlations.
  void resetHeading(T v) {
    A.row(2).setZero();
    A.col(2).setZero();
    B.row(2).setZero();
    A(2, 2) = v;
  }

  /// Element (i, j) of P, i, j in 0..5 (attitude 0-2, bias 3-5).
  T& at(int i, int j) {
    if (i > j) std::swap(i, j);
    if (j < 3) return A(i, j);
    if (i < 3) return B(i, j - 3);
    return C(i - 3, j - 3);
  }
  T at(int i, int j) const { return const_cast<AttitudeKf*>(this)->at(i, j); }
  T& dx(int i) { return i < 3 ? dx_att(i) : dx_bias(i - 3); }

  /// Scalar measurement y = h x + v with variance r, its gain confined to the states whose bit is
  /// set in mask (bit i: state i). With u = P h and s = h u + r, the gain K_i = u_i / s on the
  /// states it may correct and 0 elsewhere; the Joseph form of that gain gives
  /// P'_ij = P_ij - u_i u_j / s unless both i and j are confined (then P'_ij = P_ij). The
  /// innovation is taken relative to the corrections gathered so far (y - h dx). Returns y^2 / s,
  /// negative when s is not positive (nothing changed).
  T scalarUpdate(const T (&h)[6], T y, T r, unsigned mask) {
    T u[6];
    T s = r;
    for (int i = 0; i < 6; ++i) {
      T v = T(0);
      for (int j = 0; j < 6; ++j) v += at(i, j) * h[j];
      u[i] = v;
      s += h[i] * v;
    }
    if (!(s > T(0))) return T(-1);
#ifndef AZIMUTH_NO_INTERVAL_TAP
    if (log && log->n < KfMeasurementLog<T>::kMax) {
      for (int i = 0; i < 6; ++i) log->h[log->n][i] = h[i];
      log->y[log->n] = y;
      log->r[log->n++] = r;
    }
#endif
    const T inv = T(1) / s;
    for (int i = 0; i < 6; ++i) y -= h[i] * dx(i);
    for (int i = 0; i < 6; ++i)
      for (int j = i; j < 6; ++j)
        if (((mask >> i) | (mask >> j)) & 1u) {
          const T v = at(i, j) - u[i] * u[j] * inv;
          at(i, j) = v;
          if (j < 3) A(j, i) = v;
          if (i >= 3) C(j - 3, i - 3) = v;
        }
    for (int i = 0; i < 6; ++i)
      if ((mask >> i) & 1u) dx(i) += u[i] * inv * y;
    last_y = y;
    last_s = s;
    return y * y * inv;
  }

  /// Tilt measurement y = (d_x, d_y) + J e with variance r [rad^2] per axis (J: the bias columns
  /// of H, the low-pass's lag), as two scalar updates in turn; the gain never reaches the heading
  /// (gravity says nothing about it), nor the bias unless learn_bias. False when S is not
  /// positive definite.
  bool tiltUpdate(T y0, T y1, const Eigen::Matrix<T, 2, 3>& J, T r, bool learn_bias = true) {
    const unsigned mask = learn_bias ? 0x3bu : 0x03u;
    const T h0[6] = {T(1), T(0), T(0), J(0, 0), J(0, 1), J(0, 2)};
    const T h1[6] = {T(0), T(1), T(0), J(1, 0), J(1, 1), J(1, 2)};
    const T n0 = scalarUpdate(h0, y0, r, mask);
    if (n0 < T(0)) return false;
    const T n1 = scalarUpdate(h1, y1, r, mask);
    if (n1 < T(0)) return false;
    tilt_nis = n0 + n1;
    return true;
  }

  /// Heading measurement y = d_z + hx d_x + hy d_y with variance r [rad^2]; only the heading is
  /// corrected (a magnetometer must not tilt the estimate, nor teach the bias).
  bool headingUpdate(T y, T hx, T hy, T r) {
    const T h[6] = {hx, hy, T(1), T(0), T(0), T(0)};
    const T nis = scalarUpdate(h, y, r, 0x04u);
    if (nis < T(0)) return false;
    heading_nis = nis;
    return true;
  }

  /// Innovation variance of a heading measurement before its noise: H P H^T.
  AZIMUTH_INLINE T headingVariance(T hx, T hy) const {
    return hx * (hx * A(0, 0) + T(2) * (hy * A(0, 1) + A(0, 2))) +
           hy * (hy * A(1, 1) + T(2) * A(1, 2)) + A(2, 2);
  }

  /// Bias measurement along the unit vector u_b: z = u . b_true + v [rad/s], variance r
  /// [rad^2/s^2].
  bool biasUpdate(const Vec3<T>& u_b, T z, T r) {
    const T h[6] = {T(0), T(0), T(0), u_b.x(), u_b.y(), u_b.z()};
    return scalarUpdate(h, z - u_b.dot(bias_b), r, 0x3fu) >= T(0);
  }
  /// Bias measurement z [rad/s] with variance r [rad^2/s^2] per axis: three scalar updates in
  /// turn, which with a diagonal R is the same as one of dimension 3.
  bool biasUpdate(const Vec3<T>& z, T r) {
    for (int a = 0; a < 3; ++a)
      if (!biasUpdate(Vec3<T>::Unit(a), z(a), r)) return false;
    return true;
  }

  /// Applies the corrections gathered since the last commit and returns the attitude part [rad];
  /// the bias is kept within +-bias_bound per axis [rad/s].
  AZIMUTH_INLINE Vec3<T> commit(T bias_bound) {
    const Vec3<T> d = dx_att;
    q_nb = so3::lplus(q_nb, d).normalized();
    bias_b = (bias_b + dx_bias).cwiseMax(-bias_bound).cwiseMin(bias_bound);
    dx_att.setZero();
    dx_bias.setZero();
    return d;
  }

  /// True when the state is finite and the variances non-negative (a NaN anywhere in P reaches
  /// the sum).
  bool healthy() const {
    const T sum = A.sum() + B.sum() + C.sum() + q_nb.w + q_nb.x + q_nb.y + q_nb.z + bias_b.sum();
    return std::isfinite(sum) && A(0, 0) >= T(0) && A(1, 1) >= T(0) && A(2, 2) >= T(0) &&
           C(0, 0) >= T(0) && C(1, 1) >= T(0) && C(2, 2) >= T(0);
  }
};

}  // namespace azimuth::parts
