// Complementary filter (the paper's CF, refs. [16, 18, 20]): the gyro-integrated attitude is
// blended with the accelerometer + magnetometer attitude by gain factors, in quaternion form:
// each step turns the prediction a fraction k = dt / tau of the way towards the measured tilt
// (about a horizontal axis) and towards the measured heading (about the vertical). This is the
// angle-blending theta = a (theta + w dt) + (1 - a) theta_acc with a = 1 - dt/tau, done on the
// rotation so it holds at any attitude.
#pragma once

#include "azimuth/core/filters/filter_base.hpp"
#include "azimuth/core/params.hpp"

namespace azimuth {

template <typename T>
struct ComplementaryParams {
  T tau_acc = T(2.0);    ///< [s] time constant of the tilt correction
  T tau_mag = T(5.0);    ///< [s] time constant of the heading correction
  T declination = T(0);  ///< [rad], east positive

  static const auto& table() {
    using P = ComplementaryParams;
    static constexpr ParamTable<P, 3> t{{
        AZ_PARAM(P, tau_acc, "s", 1e-3, 1e4, false, false, "time constant of the tilt correction"),
        AZ_PARAM(P, tau_mag, "s", 1e-3, 1e4, false, false,
                 "time constant of the heading correction"),
        AZ_DECLINATION(P),
    }};
    return t;
  }
};

template <typename T>
struct ComplementaryState : AttitudeOnlyState<T> {};

template <typename T>
struct ComplementaryDiagnostics {
  T tilt_error = T(0);     ///< [rad] angle between measured and predicted gravity
  T heading_error = T(0);  ///< [rad] measured minus predicted heading
  std::uint32_t flags = 0;
};

template <typename T>
class Complementary : public AZIMUTH_FILTER_BASE(Complementary) {
  AZIMUTH_FILTER_PREAMBLE(Complementary)

 public:
  std::uint32_t update(const Vec3<T>& gyr_b, const Vec3<T>& acc_b, const Vec3<T>& mag_b, T dt) {
    const SampleUse<T> use = checkSample(gyr_b, acc_b, mag_b, dt);
    std::uint32_t flags = use.flags;
    const bool use_mag = use.mag;  // 6D when the magnetometer sample is NaN
    if (!state_.initialised) {
      if (!initialAttitude(acc_b, mag_b, use_mag, params_.declination, kMinHorizontalFieldRatio<T>,
                           state_.q_nb, state_.heading_known)) {
        return this->finish(flags | kStatusNotInitialised);
      }
      state_.initialised = true;
      return this->finish(flags | kStatusInitialised);
    }
    Quaternion<T>& q = state_.q_nb;
    if (use.gyr && !(flags & kStatusBadDt)) q = (q * Quaternion<T>::exp(gyr_b * dt)).normalized();
    const T step = (flags & kStatusBadDt) ? T(0) : dt;
    if (use.acc) {
      const Vec3<T> up_n = q.rotate(acc_b / acc_b.norm());
      const Vec3<T> c = shortestArc(up_n, Vec3<T>(T(0), T(0), T(-1))).log();
      diag_.tilt_error = c.norm();
      q = (Quaternion<T>::exp(c * std::min(T(1), step / params_.tau_acc)) * q).normalized();
      flags |= kStatusTiltUpdate;
    }
    if (use_mag) {
      const Vec3<T> h_n = q.rotate(mag_b);
      if (std::hypot(h_n.x(), h_n.y()) > kMinHorizontalFieldRatio<T> * h_n.norm()) {
        // The field's azimuth in n should be the declination; the excess is heading error.
        const T err = wrapPi(std::atan2(h_n.y(), h_n.x()) - params_.declination);
        diag_.heading_error = -err;
        const T k = state_.heading_known ? std::min(T(1), step / params_.tau_mag) : T(1);
        q = (Quaternion<T>::exp(Vec3<T>(T(0), T(0), -err * k)) * q).normalized();
        state_.heading_known = true;
        flags |= kStatusHeadingUpdate;
      } else {
        flags |= kStatusMagUnusable;
      }
    }
    if (!state_.heading_known) flags |= kStatusHeadingUnknown;
    return this->finish(flags);
  }

  const Quaternion<T>& quaternion() const { return state_.q_nb; }
};

}  // namespace azimuth
