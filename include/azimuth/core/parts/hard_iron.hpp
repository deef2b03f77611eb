// Online hard-iron estimate (heap-free). A magnet fixed to the sensor adds a constant field b_b
// to every magnetometer sample, m_b = R^T h_n + b_b, so while the body turns the samples lie on a
// sphere of radius |h_n| about b_b. The sphere in linear form, |m|^2 = 2 m.b + c with
// c = |h|^2 - |b|^2, is fitted by recursive least squares with exponential forgetting:
// theta = [b; c], phi = [2 m; 1], y = |m|^2. The covariance of theta is P * s_e^2 with s_e^2 the
// mean squared a-priori residual (over a fifth of the fit's memory), which tells whether the body
// has turned enough for the offset to be determined. At rest the samples are a noise cloud and
// the best sphere is a small one around it (radius ~ the noise): a user must compare the radius
// with the field's known norm (Qkf does). reset() when the field changes abruptly, so
// that the fit does not mix old and new samples. Values are scaled by the field's norm (setScale)
// so that float keeps the precision and the fit works in any unit.
#pragma once

#include "azimuth/core/math/types.hpp"

namespace azimuth::parts {

template <typename T>
struct HardIronFit {
  Vec3<T> offset_b = Vec3<T>::Zero();  ///< hard-iron offset in the sensor frame [input unit]
  T radius = T(0);                     ///< |h|, the field without the offset [input unit]
  T offset_sigma = T(1e30);            ///< largest 1-sigma of the offset's components [input unit]
  T residual_rms = T(1e30);            ///< rms of |m - b| - radius [input unit]
};

template <typename T>
class HardIronEstimator {
 public:
  HardIronEstimator() { reset(); }

  /// Sets the unit scale (the field's norm, in the input unit); a change restarts the fit.
  void setScale(T s) {
    if (s > T(0) && std::fabs(s - scale_) > T(0.2) * scale_) {
      scale_ = s;
      reset();
    }
  }
  T scale() const { return scale_; }

  void reset() {
    theta_.setZero();
    P_ = Mat4::Identity() * kPInit;
    res2_ = kRes2Init;
    samples_ = T(0);
  }

  /// One magnetometer sample mag_b [input unit]; tau [s] is the memory of the fit, dt [s] the
  /// time since the previous sample fitted.
  void update(const Vec3<T>& mag_b, T tau, T dt) {
    const Vec3<T> m = mag_b / scale_;
    Vec4 phi;
    phi(0) = T(2) * m.x();
    phi(1) = T(2) * m.y();
    phi(2) = T(2) * m.z();
    phi(3) = T(1);
    const T y = m.squaredNorm();
    const T lambda = exp_lambda_(-dt / tau);
    const Vec4 Pphi = P_ * phi;
    const T denom = lambda + phi.dot(Pphi);
    if (!(denom > T(0))) return;
    const Vec4 k = Pphi / denom;
    const T e = y - phi.dot(theta_);
    theta_ += k * e;
    Mat4 P = (P_ - k * Pphi.transpose()) / lambda;
    P = T(0.5) * (P + P.transpose());
    // Directions the motion does not excite would grow without bound under forgetting: cap them.
    for (int i = 0; i < 4; ++i) {
      if (!(P(i, i) <= kPInit)) {
        const T s = std::sqrt(kPInit / std::max(P(i, i), kPInit));
        P.row(i) *= s;
        P.col(i) *= s;
      }
    }
    P_ = P;
    // The residual's own memory is shorter, so that it tells how well the current sphere fits.
    res2_ += (T(1) - exp_res_(-dt / (kResidualMemory * tau))) * (e * e - res2_);
    samples_ = std::min(samples_ + dt, tau);
    if (!P_.allFinite() || !theta_.allFinite() || !std::isfinite(res2_)) reset();
  }

  HardIronFit<T> fit() const {
    HardIronFit<T> f;
    if (samples_ <= T(0)) return f;
    f.offset_b = theta_.template head<3>() * scale_;
    const T r2 = theta_(3) + theta_.template head<3>().squaredNorm();
    f.radius = r2 > T(0) ? std::sqrt(r2) * scale_ : T(0);
    const T pmax = P_.diagonal().template head<3>().maxCoeff();
    f.offset_sigma = std::sqrt(std::max(pmax, T(0)) * res2_) * scale_;
    // e is a residual of |m|^2: e = 2 r dr (scaled units).
    f.residual_rms =
        r2 > T(0) ? std::sqrt(res2_) / (T(2) * std::sqrt(r2)) * scale_ : f.residual_rms;
    return f;
  }

 private:
  using Vec4 = Eigen::Matrix<T, 4, 1>;
  using Mat4 = Eigen::Matrix<T, 4, 4>;
  static constexpr T kPInit = T(100);  ///< prior variance of theta (scaled units)
  /// Prior mean squared residual: a misfit of a tenth of the radius, (2 r dr)^2 scaled, so that
  /// a fit is not trusted before its residual has been seen.
  static constexpr T kRes2Init = T(0.03);
  static constexpr T kResidualMemory = T(0.2);  ///< of tau
  Vec4 theta_;
  Mat4 P_;
  T res2_ = kRes2Init;
  T samples_ = T(0);                   ///< time fitted, up to tau [s]
  T scale_ = T(1);                     ///< [input unit]
  CachedExp<T> exp_lambda_, exp_res_;  // the exponents repeat at a fixed rate
};

}  // namespace azimuth::parts
