// Self-consistency (heap-free): what the default filter learns from its own innovations about the
// sensor it is given, so that a worse sensor is trusted less without a user touching a parameter.
//
// The innovations of a filter whose model is right have the spread its covariance predicts: their
// normalised squares (NIS) average 1 per degree of freedom. Both measurements here carry errors
// that are not white (the tilt: the low-passed linear acceleration and the low-pass's lag; the
// heading: the magnetometer's orientation-dependent errors), which the filter weighs as
// white-equivalent noise (larger than their variance, as their correlation asks). The NIS is
// therefore taken against each innovation's own predicted variance, S = H P H^T + the variance of
// the measurement's error (not its white equivalent). Covariance matching (Mehra 1972; the
// Sage-Husa adaptive filter) learns, with the memory kLearnTime:
//   sigma_e^2, sigma_a^2  the variance of the heading's (tilt's) errors beyond the model: the
//       mean of y^2 - S over the updates (each clipped to kMaxNis of its spread). They enter the
//       NIS that is reported (diagnostics, `azimuth eval`) and nothing else: the filter's weights
//       do not use them. A reported NIS near 1 with learning on therefore says that the excess
//       is steady, not that the model's covariance alone is right (learn = false reports the NIS
//       against the model's variance only).
//   beta  a factor on the gyro's noise (its errors: scale factor, misalignment, timing), from the
//       excess that the tilt and the heading show at once: an error of the gyro turns the
//       estimate about every axis, so both channels' innovations exceed their spread, where a
//       linear acceleration shows in the tilt only and a magnetometer's error in the heading only.
//       The evidence is the smaller of the two channels' NIS against the white-equivalent
//       variance the updates used, each averaged over kPersistTime. This one the filter uses: a
//       worse gyro is trusted less, and the accelerometer and magnetometer correct it sooner. It
//       never goes below 1 (the default gyro is a calibrated one) nor above kMaxBeta.
#pragma once

#include "azimuth/core/math/types.hpp"

namespace azimuth::parts {

template <typename T>
struct NoiseLevels {
  static constexpr T kLearnTime = T(20);   ///< memory of the levels [s]
  static constexpr T kPersistTime = T(3);  ///< averaging of each channel's NIS for beta [s]
  static constexpr T kMaxNis = T(9);       ///< per degree of freedom
  static constexpr T kMaxBeta = T(1000);

  struct Params {
    bool learn = true;  ///< false: beta stays 1, sigma_e 0 (the model's noise as given)
  };
  struct Coefficients {
    T rate = T(0);  ///< learning gain per measurement interval
    T k_lp = T(0);  ///< gain of the channels' NIS averages
  };
  struct State {
    T log_beta = T(0);
    T sigma_e2 = T(0);  ///< the heading's non-white error variance [rad^2]
    T sigma_a2 = T(0);  ///< the tilt's: the linear acceleration the low-pass leaves [rad^2]
    T tilt_lp = T(1), heading_lp = T(1);  ///< each channel's NIS averaged over kPersistTime
    T beta() const { return fmath::exp(log_beta); }
  };

  static Coefficients setup(T interval_dt) {
    return {interval_dt / kLearnTime, T(1) - fmath::exp(-interval_dt / kPersistTime)};
  }

  /// A tilt update: nis the NIS per degree of freedom against the white-equivalent variance the
  /// update used, y2 = |y|^2 over its 2 axes [rad^2], `own` the variance per axis of the
  /// innovation itself by the model. Returns the NIS per degree of freedom against
  /// own + sigma_a^2.
  static T tilt(const Params& p, const Coefficients& c, State& s, T nis, T y2, T own) {
    const T S = own + s.sigma_a2;
    const T nis_own = T(0.5) * y2 / S;
    if (!p.learn || !(nis_own >= T(0))) return nis_own;
    const T excess = std::min(T(0.5) * y2, kMaxNis * S) - own;
    s.sigma_a2 = std::max(T(0), s.sigma_a2 + c.rate * (excess - s.sigma_a2));
    s.tilt_lp += c.k_lp * (std::min(nis, kMaxNis) - s.tilt_lp);
    return nis_own;
  }
  /// A heading update of innovation y [rad] whose white-equivalent variance the update used is
  /// `spread` (H P H^T + r) [rad^2]. Returns its NIS against spread + sigma_e^2.
  static T heading(const Params& p, const Coefficients& c, State& s, T y, T spread) {
    const T S = spread + s.sigma_e2;
    const T nis = y * y / S;
    if (!p.learn || !(nis >= T(0))) return nis;
    const T excess = std::min(y * y, kMaxNis * S) - spread;
    s.sigma_e2 = std::max(T(0), s.sigma_e2 + c.rate * (excess - s.sigma_e2));
    s.heading_lp += c.k_lp * (std::min(nis, kMaxNis) - s.heading_lp);
    const T both = std::min(s.tilt_lp, s.heading_lp);
    s.log_beta = std::max(T(0), std::min(kLogMaxBeta, s.log_beta + c.rate * (both - T(1))));
    return nis;
  }

 private:
  static constexpr T kLogMaxBeta = T(6.9077553);  ///< log(kMaxBeta), without the C library
};

}  // namespace azimuth::parts
