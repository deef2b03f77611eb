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
//   rest     z = b_true + v,                           H = [0 | I]
// The gain of the tilt update is confined to leave the heading alone (gravity says nothing about
// it), and the bias too when the measurement is not trusted to teach it; the heading update's to
// change nothing but the heading (a magnetometer must not tilt the estimate, nor teach the bias).
// With a gain confined to a set of states the Joseph form (I - K H) P (I - K H)^T + K R K^T,
// exact for any gain, reduces to P' = P - U with U = P H^T S^-1 H P (the optimal reduction)
// everywhere except the entries whose row and column are both confined, which keep their value
// (docs/adaptive.md derives it). P is kept in blocks [[A, B], [B^T, C]]: A attitude (symmetric),
// B attitude-bias, C bias (symmetric). The bias is a bounded quantity (Gauss-Markov); its estimate
// is projected into |b_i| <= bound (a constrained Kalman filter's projection).
//
// The updates of one sample are sequential in P; their corrections are gathered in dx and applied
// to q and b once, by commit(). A later update's innovation is taken relative to the corrections
// already gathered (y - H dx), which is what computing it after applying them would give to
// first order.
#pragma once

#include "azimuth/core/so3.hpp"

namespace azimuth::parts {

template <typename T>
struct AttitudeKf {
  Quaternion<T> q_nb = Quaternion<T>::identity();
  Vec3<T> bias_b = Vec3<T>::Zero();  ///< [rad/s]
  Mat3<T> A = Mat3<T>::Zero(), B = Mat3<T>::Zero(), C = Mat3<T>::Zero();
  Vec3<T> dx_att = Vec3<T>::Zero(), dx_bias = Vec3<T>::Zero();  ///< corrections not yet applied
  T tilt_nis = T(0), heading_nis = T(0);  ///< y^T S^-1 y of the last tilt and heading updates

  /// Starts at q with attitude variances (tilt, tilt, heading) [rad^2] and bias variance [rad^2/s^2].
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
    q_nb = so3::rplus(q_nb, Vec3<T>(w_b * dt)).normalized();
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
    const T qa = q_att;
    A(0, 0) -= M(0, 0) - qa;
    A(1, 1) -= M(1, 1) - qa;
    A(2, 2) -= M(2, 2) - qa;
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

  /// Tilt measurement y = (d_x, d_y) + J e with variance r [rad^2] per axis (J: the bias columns
  /// of H, the low-pass's lag); learn_bias false confines the gain to the tilt. False when S is not
  /// positive definite.
  AZIMUTH_INLINE bool tiltUpdate(T y0, T y1, const Eigen::Matrix<T, 2, 3>& J, T r,
                                 bool learn_bias = true) {
    // V = P H^T (6x2): rows 0-2 (attitude) A E^T + B J^T, rows 3-5 (bias) B^T E^T + C J^T,
    // with E = [I_2 0]. va[i][m], vb[i][m] for the measurement axis m.
    T va[3][2], vb[3][2];
    for (int i = 0; i < 3; ++i)
      for (int m = 0; m < 2; ++m) {
        va[i][m] = A(i, m) + B(i, 0) * J(m, 0) + B(i, 1) * J(m, 1) + B(i, 2) * J(m, 2);
        vb[i][m] = B(m, i) + C(i, 0) * J(m, 0) + C(i, 1) * J(m, 1) + C(i, 2) * J(m, 2);
      }
    // S = H V + R: H V = E (rows 0-1 of the attitude part) + J (bias part).
    T s[2][2];
    for (int m = 0; m < 2; ++m)
      for (int n = 0; n < 2; ++n)
        s[m][n] = va[m][n] + J(m, 0) * vb[0][n] + J(m, 1) * vb[1][n] + J(m, 2) * vb[2][n];
    const T s00 = s[0][0] + r, s01 = T(0.5) * (s[0][1] + s[1][0]), s11 = s[1][1] + r;
    const T det = s00 * s11 - s01 * s01;
    if (!(det > T(0)) || !(s00 > T(0))) return false;
    const T inv = T(1) / det;
    const T i00 = s11 * inv, i01 = -s01 * inv, i11 = s00 * inv;
    // Relative to the corrections gathered so far: y - H dx.
    y0 -= dx_att.x() + J(0, 0) * dx_bias.x() + J(0, 1) * dx_bias.y() + J(0, 2) * dx_bias.z();
    y1 -= dx_att.y() + J(1, 0) * dx_bias.x() + J(1, 1) * dx_bias.y() + J(1, 2) * dx_bias.z();
    tilt_nis = y0 * (i00 * y0 + i01 * y1) + y1 * (i01 * y0 + i11 * y1);
    T wa[3][2], wb[3][2];  // W = V S^-1
    for (int i = 0; i < 3; ++i) {
      wa[i][0] = i00 * va[i][0] + i01 * va[i][1];
      wa[i][1] = i01 * va[i][0] + i11 * va[i][1];
      wb[i][0] = i00 * vb[i][0] + i01 * vb[i][1];
      wb[i][1] = i01 * vb[i][0] + i11 * vb[i][1];
    }
    // P' = P - W V^T except where row and column are both confined: the heading (2), and the
    // bias (3-5) when it does not learn.
    for (int i = 0; i < 3; ++i)
      for (int j = i; j < 3; ++j) {
        if (i == 2) continue;
        const T a = A(i, j) - (wa[i][0] * va[j][0] + wa[i][1] * va[j][1]);
        A(i, j) = a;
        A(j, i) = a;
      }
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (i < 2 || learn_bias) B(i, j) -= wa[i][0] * vb[j][0] + wa[i][1] * vb[j][1];
    if (learn_bias) {
      for (int i = 0; i < 3; ++i)
        for (int j = i; j < 3; ++j) {
          const T c = C(i, j) - (wb[i][0] * vb[j][0] + wb[i][1] * vb[j][1]);
          C(i, j) = c;
          C(j, i) = c;
        }
      for (int i = 0; i < 3; ++i) dx_bias(i) += wb[i][0] * y0 + wb[i][1] * y1;
    }
    // The heading row of the gain is confined to zero.
    dx_att.x() += wa[0][0] * y0 + wa[0][1] * y1;
    dx_att.y() += wa[1][0] * y0 + wa[1][1] * y1;
    return true;
  }

  /// Heading measurement y = d_z + hx d_x + hy d_y with variance r [rad^2]; only the heading is
  /// corrected.
  AZIMUTH_INLINE bool headingUpdate(T y, T hx, T hy, T r) {
    T ph[6];  // P H^T
    for (int i = 0; i < 3; ++i) {
      ph[i] = hx * A(i, 0) + hy * A(i, 1) + A(i, 2);
      ph[3 + i] = hx * B(0, i) + hy * B(1, i) + B(2, i);
    }
    const T s = hx * ph[0] + hy * ph[1] + ph[2] + r;
    if (!(s > T(0))) return false;
    const T k = ph[2] / s;
    y -= dx_att.z() + hx * dx_att.x() + hy * dx_att.y();
    heading_nis = y * y / s;
    // Row and column 2 of P: P_2j -= k ph_j (j != 2), P_22 -= ph_2^2 / s.
    A(2, 0) = A(0, 2) = A(2, 0) - k * ph[0];
    A(2, 1) = A(1, 2) = A(2, 1) - k * ph[1];
    A(2, 2) -= k * ph[2];
    B(2, 0) -= k * ph[3];
    B(2, 1) -= k * ph[4];
    B(2, 2) -= k * ph[5];
    dx_att.z() += k * y;
    return true;
  }

  /// Innovation variance of a heading measurement before its noise: H P H^T.
  AZIMUTH_INLINE T headingVariance(T hx, T hy) const {
    return hx * (hx * A(0, 0) + T(2) * (hy * A(0, 1) + A(0, 2))) +
           hy * (hy * A(1, 1) + T(2) * A(1, 2)) + A(2, 2);
  }

  /// Bias measurement z [rad/s] with variance r [rad^2/s^2] per axis (a rest segment's mean rate):
  /// three scalar updates in turn, which with a diagonal R is the same as one of dimension 3.
  bool biasUpdate(const Vec3<T>& z, T r) {
    for (int a = 0; a < 3; ++a) {
      T ph[6];  // P H^T for H = e_(3 + a): column 3 + a of P
      for (int i = 0; i < 3; ++i) {
        ph[i] = B(i, a);
        ph[3 + i] = C(i, a);
      }
      const T s = ph[3 + a] + r;
      if (!(s > T(0))) return false;
      const T inv = T(1) / s;
      const T y = z(a) - bias_b(a) - dx_bias(a);
      for (int i = 0; i < 3; ++i)
        for (int j = i; j < 3; ++j) {
          const T av = A(i, j) - ph[i] * ph[j] * inv;
          A(i, j) = av;
          A(j, i) = av;
          const T cv = C(i, j) - ph[3 + i] * ph[3 + j] * inv;
          C(i, j) = cv;
          C(j, i) = cv;
        }
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) B(i, j) -= ph[i] * ph[3 + j] * inv;
      for (int i = 0; i < 3; ++i) {
        dx_att(i) += ph[i] * inv * y;
        dx_bias(i) += ph[3 + i] * inv * y;
      }
    }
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
