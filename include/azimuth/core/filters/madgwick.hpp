// Madgwick's gradient-descent filter (Madgwick 2010/2011): q' = 1/2 q * (0, w) - beta grad/|grad|
// with grad = J^T f of the objective f(q) = [R(q)^T u_n - a; R(q)^T b_n - m] (unit vectors,
// u_n = (0, 0, -1) the specific-force direction at rest in NED, b_n = (|h_xy|, 0, h_z) the
// measured field h_n = R(q) m levelled onto the north-down plane). Written in this library's
// conventions (q_nb, NED) from the objective itself: the reference b_n is used with its true
// magnitude. The widely copied C code stores b_x and b_z in variables named "_2bx" / "_2bz" and
// uses them where the objective needs 2 b_x and 2 b_z: its field reference is half the measured
// field, which this implementation does not repeat.
#pragma once

#include "azimuth/core/filters/filter_base.hpp"
#include "azimuth/core/params.hpp"

namespace azimuth {

template <typename T>
struct MadgwickParams {
  T beta = T(0.12);  ///< [rad/s] gradient step gain (BROAD's published trial-agnostic value)
  T declination = T(0);

  static const auto& table() {
    using P = MadgwickParams;
    static constexpr ParamTable<P, 2> t{{
        AZ_PARAM(P, beta, "rad/s", 0, 10, false, false, "gradient step gain"),
        AZ_DECLINATION(P),
    }};
    return t;
  }
};

template <typename T>
struct MadgwickState : AttitudeOnlyState<T> {};

template <typename T>
struct MadgwickDiagnostics {
  T objective = T(0);  ///< |f(q)| of the last step
  std::uint32_t flags = 0;
};

template <typename T>
class Madgwick : public AZIMUTH_FILTER_BASE(Madgwick) {
  AZIMUTH_FILTER_PREAMBLE(Madgwick)

 public:
  /// The objective f(q) and its Jacobian (rows 0-2 gravity, 3-5 field).
  static void objective(const Quaternion<T>& q, const Vec3<T>& a, const Vec3<T>* m,
                        Eigen::Matrix<T, 6, 1>& f, Eigen::Matrix<T, 6, 4>& J) {
    const Vec3<T> up(T(0), T(0), T(-1));
    f.template head<3>() = rotateInverseQuadratic(q, up) - a;
    J.template topRows<3>() = rotateInverseJacobian(q, up);
    if (m) {
      const Vec3<T> h = q.rotate(*m);
      const Vec3<T> b(std::hypot(h.x(), h.y()), T(0), h.z());
      f.template tail<3>() = rotateInverseQuadratic(q, b) - *m;
      J.template bottomRows<3>() = rotateInverseJacobian(q, b);
    } else {
      f.template tail<3>().setZero();
      J.template bottomRows<3>().setZero();
    }
  }

  std::uint32_t update(const Vec3<T>& gyr_b, const Vec3<T>& acc_b, const Vec3<T>& mag_b, T dt) {
    SampleUse<T> use;
    std::uint32_t flags = 0;
    if (magneticStartUp(state_, gyr_b, acc_b, mag_b, dt, params_.declination, use, flags))
      return this->finish(flags);
    const bool use_mag = use.mag;  // 6D when the magnetometer sample is NaN
    Quaternion<T>& q = state_.q_nb;
    const Vec3<T> w = use.gyr ? gyr_b : Vec3<T>::Zero();
    Vec4<T> qdot = T(0.5) * (q * Quaternion<T>(T(0), w.x(), w.y(), w.z())).wxyz();
    if (use.acc) {
      Eigen::Matrix<T, 6, 1> f;
      Eigen::Matrix<T, 6, 4> J;
      const Vec3<T> m = use_mag ? Vec3<T>(mag_b.normalized()) : Vec3<T>::Zero();
      objective(q, acc_b.normalized(), use_mag ? &m : nullptr, f, J);
      const Vec4<T> grad = J.transpose() * f;
      diag_.objective = f.norm();
      if (grad.norm() > T(0)) qdot -= params_.beta * grad.normalized();
      flags |= kStatusTiltUpdate | (use_mag ? std::uint32_t{kStatusHeadingUpdate} : 0u);
      state_.heading_known = state_.heading_known || use_mag;
    }
    q = Quaternion<T>::fromWxyz(q.wxyz() + qdot * dt).normalized();
    if (!state_.heading_known) flags |= kStatusHeadingUnknown;
    return this->finish(flags);
  }

  /// q_nb in the declination-corrected (true north) frame when a declination is set.
  Quaternion<T> quaternion() const {
    return Quaternion<T>::exp(Vec3<T>(T(0), T(0), params_.declination)) * state_.q_nb;
  }
};

}  // namespace azimuth
