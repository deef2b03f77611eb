// The linear quaternion Kalman filter of the paper (q-KF, section 4, eqs. 18-30).
//
// State: x = q_nb (Hamilton, scalar first, NED navigation frame), covariance P (4x4).
// Prediction (eqs. 18-26): q_k^- = A_k q_{k-1}, with the body rate w_b [rad/s] of the gyro:
//   exponential (default): A = rightMatrix(Exp(w dt)), exact for a rate constant over dt;
//   first order (eq. 24):  A = I + Omega[w] dt, Omega[w] = rightMatrix((0, w)) / 2 (eq. 19).
//   Q_k = (dt/2)^2 Xi(q) Sigma_g Xi(q)^T, Sigma_g = sigma_g^2 I (eqs. 25-26).
// Measurement (eqs. 27-28): z = the quaternion from the Euler angles of the accelerometer
// (eqs. 9-10) and the tilt-compensated magnetometer heading (eqs. 1-2), H = I, aligned in sign
// with the prediction (q and -q are the same attitude). R_k is propagated from the sensor
// noise (see measurementCovariance() and docs/paper-qkf.md) and given a large variance along z
// itself, the direction a unit quaternion's error cannot take.
// Update (eq. 29) in Joseph form, then q is normalised and P projected onto the tangent space
// of the unit sphere at q.
// Without a magnetometer sample the update is tilt-only: the prediction corrected by the
// shortest rotation that aligns its gravity with the measured one, with a free heading.
#pragma once

#include <limits>

#include "azimuth/core/filters/filter_base.hpp"
#include "azimuth/core/math/linalg.hpp"
#include "azimuth/core/params.hpp"

namespace azimuth {

template <typename T>
struct PaperQkfParams : VectorFilterParams<T> {
  /// Variance given to R along the measured quaternion itself [-] (R has rank 3 otherwise).
  T radial_variance = T(1);
  /// Heading variance [rad^2] of the tilt-only update (and of P's heading after an acc-only
  /// initialisation): large, i.e. the heading is left free.
  T free_heading_variance = T(100);
  /// Magnetometer samples whose horizontal field is below this fraction of |m| are not fused.
  T min_horizontal_field_ratio = kMinHorizontalFieldRatio<T>;
  /// Rate noise [rad/s per sample] assumed when a gyro sample is missing (zero rate is used).
  T missing_gyr_noise = T(0.5);

  static const auto& table() {
    using P = PaperQkfParams;
    static constexpr ParamTable<P, 9> t{{
        AZ_VECTOR_FILTER_PARAMS(P),
        AZ_PARAM(P, radial_variance, "-", 1e-6, 1e3, false, true,
                 "variance of R along the measured quaternion (R has rank 3 otherwise)"),
        AZ_PARAM(P, free_heading_variance, "rad^2", 1e-3, 1e6, false, true,
                 "heading variance of the tilt-only update"),
        AZ_PARAM(P, min_horizontal_field_ratio, "-", 0, 0.5, false, true,
                 "fields whose horizontal part is below this fraction of |m| are not fused"),
        AZ_PARAM(P, missing_gyr_noise, "rad/s", 1e-6, 100, false, true,
                 "rate noise per sample assumed while the gyro is missing"),
    }};
    return t;
  }
};

template <typename T>
struct PaperQkfState {
  Quaternion<T> q_nb = Quaternion<T>::identity();
  Mat4<T> P = Mat4<T>::Zero();
  bool initialised = false;
  bool heading_initialised = false;
};

template <typename T>
struct PaperQkfDiagnostics {
  Quaternion<T> z = Quaternion<T>::identity();  ///< measured quaternion (sign-aligned)
  Vec4<T> innovation = Vec4<T>::Zero();         ///< z - q^- (w, x, y, z)
  T innovation_angle = T(0);                    ///< angle between z and q^- [rad]
  std::uint32_t flags = 0;                      ///< StatusFlag bits of the last update
};

template <typename T>
class PaperQkf : public AZIMUTH_FILTER_BASE(PaperQkf) {
  AZIMUTH_FILTER_PREAMBLE(PaperQkf)

 public:
  /// One step: prediction with gyr_b [rad/s] over dt [s], then the measurement update with
  /// acc_b [m/s^2] and mag_b [uT] (body frame). NaN components mark a missing sample.
  /// The first call with a valid acc (+ mag) initialises the attitude and skips prediction.
  /// Returns the StatusFlag bits (also in diagnostics().flags).
  std::uint32_t update(const Vec3<T>& gyr_b, const Vec3<T>& acc_b, const Vec3<T>& mag_b, T dt);

  /// Prediction only (eqs. 18-26). Returns the StatusFlag bits of the step.
  std::uint32_t predict(const Vec3<T>& gyr_b, T dt);
  /// Measurement update only (eqs. 27-29). mag_b may be NaN (tilt-only update).
  std::uint32_t correct(const Vec3<T>& acc_b, const Vec3<T>& mag_b);

  const Quaternion<T>& quaternion() const { return state_.q_nb; }

  /// R_k of the measured quaternion z (scalar first) from accelerometer and magnetometer noise:
  /// the navigation-frame rotation error of z has covariance
  ///   tilt: s_t^2 I about the horizontal axes, s_t = acc_noise / |f|,
  ///   heading: s_h^2 = (mag_noise / H_h)^2 + tan^2(dip) s_t^2, correlated with the tilt
  ///   about the magnetic-north axis (eq. 5: a tilt error there turns into heading error),
  /// mapped into quaternion space by dz = Psi(z) d / 2, plus radial_variance z z^T.
  static Mat4<T> measurementCovariance(const Quaternion<T>& z, T acc_noise, T acc_norm, T mag_noise,
                                       T horizontal_field, T tan_dip, T declination,
                                       T radial_variance);

 private:
  /// Eq. 29 with H = I. False (state unchanged) if P + R is not positive definite.
  bool kalmanUpdate(Quaternion<T> z, const Mat4<T>& R);
  void normaliseAndProject();
  bool initialise(const Vec3<T>& acc_b, const Vec3<T>& mag_b, std::uint32_t& flags);
};

// ---------------------------------------------------------------------------------------------
// Implementation

namespace detail {
template <typename T>
Mat4<T> navRotationCovarianceToQuat(const Quaternion<T>& z, const Mat3<T>& sigma_n,
                                    T radial_variance) {
  const Eigen::Matrix<T, 4, 3> psi = psiMatrix(z);
  const Vec4<T> v = z.wxyz();
  return T(0.25) * psi * sigma_n * psi.transpose() + radial_variance * v * v.transpose();
}
}  // namespace detail

template <typename T>
Mat4<T> PaperQkf<T>::measurementCovariance(const Quaternion<T>& z, T acc_noise, T acc_norm,
                                           T mag_noise, T horizontal_field, T tan_dip,
                                           T declination, T radial_variance) {
  const T st2 = (acc_noise / acc_norm) * (acc_noise / acc_norm);
  const T sm = mag_noise / horizontal_field;
  // Basis (m, e, d): m = horizontal magnetic north in the navigation frame, e = d x m, d = down.
  Mat3<T> basis;
  const T cd = std::cos(declination), sd = std::sin(declination);
  basis << cd, -sd, T(0), sd, cd, T(0), T(0), T(0), T(1);
  Mat3<T> s;
  s << st2, T(0), tan_dip * st2,  //
      T(0), st2, T(0),            //
      tan_dip * st2, T(0), sm * sm + tan_dip * tan_dip * st2;
  const Mat3<T> sigma_n = basis * s * basis.transpose();
  return detail::navRotationCovarianceToQuat(z, sigma_n, radial_variance);
}

template <typename T>
std::uint32_t PaperQkf<T>::predict(const Vec3<T>& gyr_b, T dt) {
  std::uint32_t flags = 0;
  if (!std::isfinite(dt) || dt < T(0)) return kStatusBadDt;
  Vec3<T> w = gyr_b;
  T sigma_g = params_.gyr_noise;
  if (!w.allFinite()) {
    flags |= kStatusGyrMissing;
    w.setZero();
    sigma_g = params_.missing_gyr_noise;
  }
  if (!state_.initialised || dt == T(0)) return flags;
  predictQuaternion(state_.q_nb, state_.P, w, dt, sigma_g, params_.propagation);  // eqs. 18-26
  normaliseAndProject();
  return flags;
}

template <typename T>
bool PaperQkf<T>::kalmanUpdate(Quaternion<T> z, const Mat4<T>& R) {
  const Vec4<T> x = state_.q_nb.wxyz();
  if (z.wxyz().dot(x) < T(0)) z = -z;  // the q / -q ambiguity: align with the prediction
  const Vec4<T> innovation = z.wxyz() - x;
  const Mat4<T>& P = state_.P;
  const Mat4<T> S = P + R;  // H = I
  Mat4<T> Kt = P;           // K = P S^-1 = (S^-1 P)^T, P and S symmetric
  if (!choleskySolve(S, Kt)) return false;
  const Mat4<T> K = Kt.transpose();
  const Mat4<T> IK = Mat4<T>::Identity() - K;
  state_.q_nb = Quaternion<T>::fromWxyz(x + K * innovation);   // eq. 29
  state_.P = IK * P * IK.transpose() + K * R * K.transpose();  // Joseph form of eq. 29
  diag_.z = z;
  diag_.innovation = innovation;
  diag_.innovation_angle = (z * state_.q_nb.conjugate()).angle();
  normaliseAndProject();
  return true;
}

template <typename T>
void PaperQkf<T>::normaliseAndProject() {
  azimuth::normaliseAndProject(state_.q_nb, state_.P);
}

template <typename T>
bool PaperQkf<T>::initialise(const Vec3<T>& acc_b, const Vec3<T>& mag_b, std::uint32_t& flags) {
  if (!acc_b.allFinite() || !(acc_b.squaredNorm() > T(0))) return false;
  const T acc_norm = acc_b.norm();
  Quaternion<T> q;
  if (mag_b.allFinite() && attitudeFromAccMag(acc_b, mag_b, params_.declination, q,
                                              params_.min_horizontal_field_ratio)) {
    const Tilt<T> tilt = tiltFromAccel(acc_b);
    const Vec3<T> h_l = levelField(mag_b, tilt.pitch, tilt.roll);
    const T hh = std::sqrt(h_l.x() * h_l.x() + h_l.y() * h_l.y());
    state_.q_nb = q;
    state_.P = measurementCovariance(q, params_.acc_noise, acc_norm, params_.mag_noise, hh,
                                     h_l.z() / hh, params_.declination, T(0));
    state_.heading_initialised = true;
  } else {
    // Tilt only; heading 0 and free.
    const Tilt<T> tilt = tiltFromAccel(acc_b);
    q = quatFromEuler(T(0), tilt.pitch, tilt.roll);
    const T st2 = (params_.acc_noise / acc_norm) * (params_.acc_noise / acc_norm);
    const Mat3<T> sigma_n = Vec3<T>(st2, st2, params_.free_heading_variance).asDiagonal();
    state_.q_nb = q;
    state_.P = detail::navRotationCovarianceToQuat(q, sigma_n, T(0));
    state_.heading_initialised = false;
    flags |= kStatusHeadingUnknown;
  }
  state_.initialised = true;
  diag_.z = q;
  diag_.innovation.setZero();
  diag_.innovation_angle = T(0);
  flags |= kStatusInitialised;
  normaliseAndProject();
  return true;
}

template <typename T>
std::uint32_t PaperQkf<T>::correct(const Vec3<T>& acc_b, const Vec3<T>& mag_b) {
  std::uint32_t flags = 0;
  if (!acc_b.allFinite())
    return kStatusAccMissing | (mag_b.allFinite() ? 0u : std::uint32_t{kStatusMagMissing});
  const T acc_norm = acc_b.norm();
  if (!(acc_norm > T(1e-3))) return kStatusAccUnusable;
  const bool mag_present = mag_b.allFinite();
  if (!mag_present) flags |= kStatusMagMissing;

  const Tilt<T> tilt = tiltFromAccel(acc_b);  // eqs. 9-10
  if (mag_present) {
    const Vec3<T> h_l = levelField(mag_b, tilt.pitch, tilt.roll);  // eq. 1
    const T hh = std::sqrt(h_l.x() * h_l.x() + h_l.y() * h_l.y());
    if (hh > params_.min_horizontal_field_ratio * mag_b.norm()) {
      const T yaw = wrapPi(headingFromLevelField(h_l) + params_.declination);  // eq. 2
      const Quaternion<T> z = quatFromEuler(yaw, tilt.pitch, tilt.roll);       // eq. 27
      if (!state_.heading_initialised) {
        // First usable magnetometer sample after an acc-only start: adopt its heading.
        state_.q_nb = z;
        state_.P = measurementCovariance(z, params_.acc_noise, acc_norm, params_.mag_noise, hh,
                                         h_l.z() / hh, params_.declination, T(0));
        state_.heading_initialised = true;
        normaliseAndProject();
        return flags | kStatusInitialised | kStatusTiltUpdate | kStatusHeadingUpdate;
      }
      const Mat4<T> R =
          measurementCovariance(z, params_.acc_noise, acc_norm, params_.mag_noise, hh, h_l.z() / hh,
                                params_.declination, params_.radial_variance);
      if (!kalmanUpdate(z, R)) return flags | kStatusNumericalError;
      return flags | kStatusTiltUpdate | kStatusHeadingUpdate;
    }
    flags |= kStatusMagUnusable;
  }
  // Tilt-only update: rotate the prediction by the shortest arc that takes the measured
  // "up" direction (f_b / |f|, rotated into n) onto the navigation up axis (0, 0, -1).
  const Quaternion<T>& q = state_.q_nb;
  const Vec3<T> up_n = q.rotate(acc_b / acc_norm);
  const Quaternion<T> z = shortestArc(up_n, Vec3<T>(T(0), T(0), T(-1))) * q;
  const T st2 = (params_.acc_noise / acc_norm) * (params_.acc_noise / acc_norm);
  const Mat3<T> sigma_n = Vec3<T>(st2, st2, params_.free_heading_variance).asDiagonal();
  if (!kalmanUpdate(z, detail::navRotationCovarianceToQuat(z, sigma_n, params_.radial_variance)))
    return flags | kStatusNumericalError;
  return flags | kStatusTiltUpdate;
}

template <typename T>
std::uint32_t PaperQkf<T>::update(const Vec3<T>& gyr_b, const Vec3<T>& acc_b, const Vec3<T>& mag_b,
                                  T dt_in) {
  // Samples beyond the physically possible are treated as missing (NaN), a refused dt as no
  // prediction: nothing impossible reaches the state.
  const SampleUse<T> use = checkSample(gyr_b, acc_b, mag_b, dt_in);
  const Vec3<T> missing = Vec3<T>::Constant(std::numeric_limits<T>::quiet_NaN());
  const Vec3<T> g = (use.flags & kStatusGyrMissing) ? missing : gyr_b;
  const Vec3<T> a = (use.flags & kStatusAccMissing) ? missing : acc_b;
  const Vec3<T> m = (use.flags & kStatusMagMissing) ? missing : mag_b;
  const T dt = (use.flags & kStatusBadDt) ? T(0) : dt_in;
  std::uint32_t flags = use.flags & (kStatusImplausible | kStatusBadDt);
  diag_.innovation.setZero();
  diag_.innovation_angle = T(0);
  if (!state_.initialised) {
    if (!g.allFinite()) flags |= kStatusGyrMissing;
    if (!m.allFinite()) flags |= kStatusMagMissing;
    if (!initialise(a, m, flags)) {
      flags |= kStatusNotInitialised;
      if (!a.allFinite()) flags |= kStatusAccMissing;
    }
  } else {
    flags |= predict(g, dt);
    flags |= correct(a, m);
    if (!state_.heading_initialised) flags |= kStatusHeadingUnknown;
  }
  return this->finish(flags);
}

extern template class PaperQkf<float>;
extern template class PaperQkf<double>;

}  // namespace azimuth
