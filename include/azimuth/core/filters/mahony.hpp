// Mahony's nonlinear complementary filter (Mahony, Hamel, Pflimlin 2008): a PI controller on
// the vector errors e = a x a_hat + m x m_hat (body frame, unit vectors; a_hat = R(q)^T u_n,
// m_hat = R(q)^T b_n with b_n the measured field levelled onto the north-down plane), driving
// w = w_gyr + Kp e + Ki integral(e). The integral term is a gyro-bias estimate.
#pragma once

#include "azimuth/core/filters/filter_base.hpp"
#include "azimuth/core/params.hpp"

namespace azimuth {

template <typename T>
struct MahonyParams {
  T kp = T(0.74);    ///< [rad/s] proportional gain (BROAD's published value)
  T ki = T(0.0012);  ///< [rad/s^2] integral gain (BROAD's published value)
  T declination = T(0);

  static const auto& table() {
    using P = MahonyParams;
    static constexpr ParamTable<P, 3> t{{
        AZ_PARAM(P, kp, "rad/s", 0, 100, false, false, "proportional gain"),
        AZ_PARAM(P, ki, "rad/s^2", 0, 10, false, false, "integral gain (gyro-bias estimate)"),
        AZ_DECLINATION(P),
    }};
    return t;
  }
};

template <typename T>
struct MahonyState : AttitudeOnlyState<T> {
  Vec3<T> integral = Vec3<T>::Zero();  ///< Ki integral(e) [rad/s]: minus the gyro bias
};

template <typename T>
struct MahonyDiagnostics {
  Vec3<T> error = Vec3<T>::Zero();  ///< e of the last step
  std::uint32_t flags = 0;
};

template <typename T>
class Mahony : public AZIMUTH_FILTER_BASE(Mahony) {
  AZIMUTH_FILTER_PREAMBLE(Mahony)

 public:
  std::uint32_t update(const Vec3<T>& gyr_b, const Vec3<T>& acc_b, const Vec3<T>& mag_b, T dt) {
    SampleUse<T> use;
    std::uint32_t flags = 0;
    if (magneticStartUp(state_, gyr_b, acc_b, mag_b, dt, params_.declination, use, flags))
      return this->finish(flags);
    const bool use_mag = use.mag;  // 6D when the magnetometer sample is NaN
    Quaternion<T>& q = state_.q_nb;
    Vec3<T> w = use.gyr ? gyr_b : Vec3<T>::Zero();
    Vec3<T> e = Vec3<T>::Zero();
    if (use.acc) {
      const Vec3<T> a_hat = q.conjugate().rotate(Vec3<T>(T(0), T(0), T(-1)));
      e += acc_b.normalized().cross(a_hat);
      flags |= kStatusTiltUpdate;
      if (use_mag) {
        const Vec3<T> m = mag_b.normalized();
        const Vec3<T> h = q.rotate(m);
        const Vec3<T> b(std::hypot(h.x(), h.y()), T(0), h.z());
        e += m.cross(q.conjugate().rotate(b));
        flags |= kStatusHeadingUpdate;
        state_.heading_known = true;
      }
      state_.integral += params_.ki * e * dt;
    }
    diag_.error = e;
    w += params_.kp * e + state_.integral;
    q = (q * Quaternion<T>::exp(w * dt)).normalized();
    if (!state_.heading_known) flags |= kStatusHeadingUnknown;
    return this->finish(flags);
  }

  Quaternion<T> quaternion() const {
    return Quaternion<T>::exp(Vec3<T>(T(0), T(0), params_.declination)) * state_.q_nb;
  }
};

}  // namespace azimuth
