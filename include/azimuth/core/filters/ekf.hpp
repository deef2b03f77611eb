// Quaternion extended Kalman filter with vector measurements, after Sabatini (2006), the paper's
// ref. [10]: state q_nb (4), gyro-driven prediction as in the q-KF (eqs. 18-26), measurement the
// normalised accelerometer and magnetometer vectors
//   y = [f_b / |f_b|; m_b / |m_b|] = h(q) = [R(q)^T u_n; R(q)^T m_n] + noise,
// u_n = (0, 0, -1) the specific force direction at rest (NED), m_n the unit reference field
// (dip learned from the first magnetometer sample, azimuth = declination), with the Jacobian
// H = dh/dq from rotateInverseJacobian (checked against numerical derivatives in the tests).
// Sabatini's state also carries accelerometer and magnetometer bias terms; this filter keeps the
// quaternion only so that it compares with the q-KF on equal terms. Unlike the q-KF, the
// magnetometer here corrects all three axes, tilt included (the paper's criticism of the EKF).
#pragma once

#include "azimuth/core/filters/filter_base.hpp"
#include "azimuth/core/math/linalg.hpp"
#include "azimuth/core/params.hpp"

namespace azimuth {

template <typename T>
struct EkfParams : VectorFilterParams<T> {
  T initial_heading_variance = T(100);  ///< [rad^2] when starting without a magnetometer

  static const auto& table() {
    using P = EkfParams;
    static constexpr ParamTable<P, 6> t{{
        AZ_VECTOR_FILTER_PARAMS(P),
        AZ_PARAM(P, initial_heading_variance, "rad^2", 1e-3, 1e6, false, true,
                 "heading variance when starting without a magnetometer"),
    }};
    return t;
  }
};

template <typename T>
struct EkfState {
  Quaternion<T> q_nb = Quaternion<T>::identity();
  Mat4<T> P = Mat4<T>::Zero();
  Vec3<T> m_ref_n = Vec3<T>::UnitX();  ///< unit reference field, NED
  bool initialised = false;
  bool field_known = false;
};

template <typename T>
struct EkfDiagnostics {
  Eigen::Matrix<T, 6, 1> innovation = Eigen::Matrix<T, 6, 1>::Zero();  ///< y - h(q^-)
  std::uint32_t flags = 0;
};

template <typename T>
class Ekf : public AZIMUTH_FILTER_BASE(Ekf) {
  AZIMUTH_FILTER_PREAMBLE(Ekf)

 public:
  std::uint32_t update(const Vec3<T>& gyr_b, const Vec3<T>& acc_b, const Vec3<T>& mag_b, T dt);

  /// h(q) and H = dh/dq for the accelerometer (rows 0-2) and magnetometer (rows 3-5).
  static void measurementModel(const Quaternion<T>& q, const Vec3<T>& m_ref_n,
                               Eigen::Matrix<T, 6, 1>& h, Eigen::Matrix<T, 6, 4>& H);

  const Quaternion<T>& quaternion() const { return state_.q_nb; }

 private:
  void learnField(const Vec3<T>& mag_b);
  template <int N>
  bool correct(const Eigen::Matrix<T, N, 1>& y, const Eigen::Matrix<T, N, 1>& h,
               const Eigen::Matrix<T, N, 4>& H, const Eigen::Matrix<T, N, 1>& r_diag,
               bool tilt_only = false);
};

template <typename T>
void Ekf<T>::measurementModel(const Quaternion<T>& q, const Vec3<T>& m_ref_n,
                              Eigen::Matrix<T, 6, 1>& h, Eigen::Matrix<T, 6, 4>& H) {
  const Vec3<T> up(T(0), T(0), T(-1));
  h.template head<3>() = rotateInverseQuadratic(q, up);
  h.template tail<3>() = rotateInverseQuadratic(q, m_ref_n);
  H.template topRows<3>() = rotateInverseJacobian(q, up);
  H.template bottomRows<3>() = rotateInverseJacobian(q, m_ref_n);
}

template <typename T>
void Ekf<T>::learnField(const Vec3<T>& mag_b) {
  // Reference field direction from the current attitude: dip from the level-frame field,
  // azimuth = the declination.
  const Vec3<T> h_n = state_.q_nb.rotate(mag_b);
  const T dip = std::atan2(h_n.z(), std::hypot(h_n.x(), h_n.y()));
  state_.m_ref_n = Vec3<T>(std::cos(dip) * std::cos(params_.declination),
                           std::cos(dip) * std::sin(params_.declination), std::sin(dip));
  state_.field_known = true;
}

// With tilt_only (gravity alone, no field: 6D) the gain is confined to the tilt: its component
// along the heading direction of q (v = Psi(q) e_z / 2, a rotation about the vertical) is
// removed, and the Joseph form gives the covariance of that gain. Gravity carries no information
// about the heading, but through the correlations of a quaternion covariance linearised over an
// unknown heading the optimal gain would move it.
template <typename T>
template <int N>
bool Ekf<T>::correct(const Eigen::Matrix<T, N, 1>& y, const Eigen::Matrix<T, N, 1>& h,
                     const Eigen::Matrix<T, N, 4>& H, const Eigen::Matrix<T, N, 1>& r_diag,
                     bool tilt_only) {
  Mat4<T>& P = state_.P;
  const Eigen::Matrix<T, N, N> S =
      H * P * H.transpose() + Eigen::Matrix<T, N, N>(r_diag.asDiagonal());
  Eigen::Matrix<T, N, 4> Kt = H * P;  // K^T = S^-1 H P
  if (!choleskySolve(S, Kt)) return false;
  Eigen::Matrix<T, 4, N> K = Kt.transpose();
  if (tilt_only) {
    const Vec4<T> v = psiMatrix(state_.q_nb).col(2).normalized();
    K -= v * (v.transpose() * K);
  }
  const Eigen::Matrix<T, N, 1> innovation = y - h;
  state_.q_nb = Quaternion<T>::fromWxyz(state_.q_nb.wxyz() + K * innovation);
  const Mat4<T> IKH = Mat4<T>::Identity() - K * H;
  P = IKH * P * IKH.transpose() + K * r_diag.asDiagonal() * K.transpose();
  diag_.innovation.template head<N>() = innovation;
  normaliseAndProject(state_.q_nb, P);
  return true;
}

template <typename T>
std::uint32_t Ekf<T>::update(const Vec3<T>& gyr_b, const Vec3<T>& acc_b, const Vec3<T>& mag_b,
                             T dt) {
  const SampleUse<T> use = checkSample(gyr_b, acc_b, mag_b, dt);
  std::uint32_t flags = use.flags;
  diag_.innovation.setZero();
  const bool use_mag = use.mag;  // 6D when the magnetometer sample is NaN
  if (!state_.initialised) {
    bool heading_known = false;
    if (!initialAttitude(acc_b, mag_b, use_mag, params_.declination, kMinHorizontalFieldRatio<T>,
                         state_.q_nb, heading_known)) {
      return this->finish(flags | kStatusNotInitialised);
    }
    const T st2 = (params_.acc_noise / acc_b.norm()) * (params_.acc_noise / acc_b.norm());
    const T sh2 = heading_known ? T(4) * st2 : params_.initial_heading_variance;
    const Mat3<T> sigma_n = Vec3<T>(st2, st2, sh2).asDiagonal();
    const Eigen::Matrix<T, 4, 3> psi = psiMatrix(state_.q_nb);
    state_.P = T(0.25) * psi * sigma_n * psi.transpose();
    state_.initialised = true;
    if (heading_known) learnField(mag_b);
    return this->finish(flags | kStatusInitialised |
                        (heading_known ? 0u : std::uint32_t{kStatusHeadingUnknown}));
  }
  if (!(flags & kStatusBadDt) && dt > T(0)) {
    const Vec3<T> w = use.gyr ? gyr_b : Vec3<T>::Zero();
    predictQuaternion(state_.q_nb, state_.P, w, dt, use.gyr ? params_.gyr_noise : T(0.5),
                      params_.propagation);
    normaliseAndProject(state_.q_nb, state_.P);
  }
  if (use.acc) {
    const T ra = (params_.acc_noise / acc_b.norm()) * (params_.acc_noise / acc_b.norm());
    Eigen::Matrix<T, 6, 1> h;
    Eigen::Matrix<T, 6, 4> H;
    if (use_mag && !state_.field_known) learnField(mag_b);
    measurementModel(state_.q_nb, state_.m_ref_n, h, H);
    bool ok;
    if (use_mag) {
      const T rm = (params_.mag_noise / mag_b.norm()) * (params_.mag_noise / mag_b.norm());
      Eigen::Matrix<T, 6, 1> y, r;
      y << acc_b / acc_b.norm(), mag_b / mag_b.norm();
      r << ra, ra, ra, rm, rm, rm;
      ok = correct<6>(y, h, H, r);
      flags |= kStatusTiltUpdate | kStatusHeadingUpdate;
    } else {
      const Vec3<T> y = acc_b / acc_b.norm();
      ok =
          correct<3>(y, h.template head<3>(), H.template topRows<3>(), Vec3<T>::Constant(ra), true);
      flags |= kStatusTiltUpdate;
    }
    if (!ok)
      flags = (flags & ~std::uint32_t(kStatusTiltUpdate | kStatusHeadingUpdate)) |
              kStatusNumericalError;
  }
  if (!state_.field_known) flags |= kStatusHeadingUnknown;
  return this->finish(flags);
}

extern template class Ekf<float>;
extern template class Ekf<double>;

}  // namespace azimuth
