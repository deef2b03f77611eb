// The heading measurement (heap-free): the azimuth of the magnetic field in the navigation frame,
// tilt-compensated with the filter's own attitude (eqs. 1-2 in vector form), against the
// declination. In relative units: the noise is given as a density relative to the field's norm.
//
// h_n = R(q) m_b; the azimuth a = atan2(h_y, h_x) should be the declination D: y = D - a. A tilt
// error d_x, d_y moves the azimuth too (eq. 5 in small-angle form), so
//   y = d_z + hx d_x + hy d_y + v,  hx = -h_z h_x / H^2,  hy = -h_z h_y / H^2,  H^2 = h_x^2 +
//   h_y^2,
// and the noise v of the field's horizontal direction has variance
//   r = N_m^2 |h|^2 / (dt H^2)   (N_m relative to |h|, per sqrt(Hz)).
// Robust weight (robust): the magnetometer's orientation-dependent errors (residual soft iron,
// nearby iron) and what is left of a disturbance are not white; an innovation beyond its
// predicted spread S = H P H^T + r is weighted as by a Cauchy likelihood, r grows by the factor
// 1 + y^2 / (kRobustScale^2 S). A heading that is wrong (a glitch of the gyro, a long dropout)
// while the field is clean gives the same large innovation, and would be corrected only at the
// reduced weight: so when the innovation, low-passed over kInnovationTau, stays beyond kLostSigmas
// of its spread and kLostMinAngle for kLostTime (net of kForgiveRate per second back within) in a
// field that has been clean for kLostCleanTime, the heading counts as lost and the filter forgets
// it (and follows the field again).
#pragma once

#include "azimuth/core/models/attitude.hpp"

namespace azimuth::parts {

template <typename T>
struct HeadingMeasurement {
  static constexpr T kRobustScale = T(1);
  static constexpr T kInnovationTau = T(1);  ///< [s]
  static constexpr T kLostSigmas = T(5);
  static constexpr T kLostMinAngle = deg2rad(T(5));  ///< [rad]
  static constexpr T kLostTime = T(10);              ///< [s]
  static constexpr T kLostCleanTime = T(30);         ///< [s]
  static constexpr T kForgiveRate = T(0.5);          ///< [s per s]
  /// Below this horizontal fraction of |h| the field has no usable azimuth.
  static constexpr T kMinHorizontalFraction = kMinHorizontalFieldRatio<T>;

  struct Params {
    T noise_density = T(0.001);     ///< N_m relative to |h| [1/sqrt(Hz)]
    T declination = T(0);           ///< [rad], east positive
    T error_scale = deg2rad(T(3));  ///< [rad] non-white heading errors; 0 = no robust weight
  };
  struct Coefficients {
    T noise_var = T(0);  ///< N_m^2 / dt
    T k_innov = T(0);    ///< low-pass gain of the innovation
  };
  struct State {
    T y_lp = T(0);
    T lost_time = T(0);
    bool primed = false;
  };
  struct Decision {
    bool usable = false;
    bool lost = false;
    T y = T(0), hx = T(0), hy = T(0), r = T(0);
  };

  static Coefficients setup(const Params& p, T dt) {
    return {p.noise_density * p.noise_density / dt, T(1) - fmath::exp(-dt / kInnovationTau)};
  }

  /// h_n: the field in n [any unit]; predicted(hx, hy) gives H P H^T for the tilt coupling.
  /// field_clean_time [s]: how long the field has passed the reference test; the heading counts
  /// as lost only in a field clean for kLostCleanTime (a field that was disturbed lately may
  /// still be, in its direction only).
  template <typename Spread>
  AZIMUTH_INLINE static Decision update(const Params& p, const Coefficients& c, State& s,
                                        const Vec3<T>& h_n, const Spread& predicted,
                                        T field_clean_time, T dt) {
    Decision d;
    const T h2 = h_n.x() * h_n.x() + h_n.y() * h_n.y();
    const T n2 = h2 + h_n.z() * h_n.z();
    if (!(h2 > kMinHorizontalFraction * kMinHorizontalFraction * n2)) return d;
    d.usable = true;
    d.y = wrapPiNear(p.declination - fastAtan2(h_n.y(), h_n.x()));
    d.hx = -h_n.z() * h_n.x() / h2;
    d.hy = -h_n.z() * h_n.y() / h2;
    d.r = c.noise_var * n2 / h2;
    const T spread = predicted(d.hx, d.hy) + d.r;
    if (!(p.error_scale > T(0))) return d;
    const T w =
        T(1) + d.y * d.y / (kRobustScale * kRobustScale * (spread + p.error_scale * p.error_scale));
    d.r *= w;
    if (!s.primed) {
      s.y_lp = d.y;
      s.primed = true;
    }
    s.y_lp = wrapPiNear(s.y_lp + c.k_innov * wrapPiNear(d.y - s.y_lp));
    const T a = std::fabs(s.y_lp);
    if (a > kLostMinAngle && a * a > kLostSigmas * kLostSigmas * spread &&
        field_clean_time >= kLostCleanTime) {
      s.lost_time += dt;
      if (s.lost_time > kLostTime) {
        d.lost = true;
        s.lost_time = T(0);
      }
    } else {
      s.lost_time = std::max(T(0), s.lost_time - kForgiveRate * dt);
    }
    return d;
  }
};

}  // namespace azimuth::parts
