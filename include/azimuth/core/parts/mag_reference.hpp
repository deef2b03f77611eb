// The magnetic reference and disturbance detection (heap-free), in relative units only: a
// magnetometer in uT, nT, gauss or normalised units gives the same decisions.
//
// The earth's field at a place has a fixed norm and dip (inclination). Both are learnt (time
// constant kRefTau while the field is clean; quickly, kWarmupRefTau, during the first
// kWarmupTime), and the current field h_n (in n with the filter's own tilt, low-passed over
// kCurrentTau so that the transients of fast motion are not taken for a disturbance) is disturbed
// when its norm departs by more than norm_threshold (relative) or its dip by more than
// dip_threshold. A disturbed field is not fused, and must stay clean kCleanTime before it is used
// again. Rejection has a bounded life: a candidate new field that stays steady for new_field_time
// while the body turns faster than kNewFieldMinRate (a field seen from many directions is the
// environment, not a passing magnet), or any disturbance lasting max_reject_time, becomes the new
// reference (new_field). The dip is compared through its sine, s = h_z / |h|: a change of the dip
// by x moves s by about x cos(dip). The tests and their defaults follow VQF's magnetic
// disturbance rejection (magNormTh, magDipTh, magNewTime, magNewMinGyr, magMaxRejectionTime).
#pragma once

#include "azimuth/core/math/types.hpp"

namespace azimuth::parts {

template <typename T>
struct MagReference {
  static constexpr T kRefTau = T(20);                    ///< [s]
  static constexpr T kWarmupTime = T(3);                 ///< [s]
  static constexpr T kWarmupRefTau = T(0.5);             ///< [s]
  static constexpr T kCurrentTau = T(0.5);               ///< [s]
  static constexpr T kCleanTime = T(1);                  ///< [s]
  static constexpr T kNewFieldMinRate = deg2rad(T(20));  ///< [rad/s]
  /// Smallest cos(dip) used to scale the dip threshold (near the magnetic poles).
  static constexpr T kMinCosDip = T(0.1);
  /// The dip's band widens by this many tilt sigmas, of a tilt sigma of at most kMaxTiltSigma
  /// [rad]: a tilt being re-acquired (after a gap) does not open the band to any field.
  static constexpr T kTiltSigmas = T(3);
  static constexpr T kMaxTiltSigma = deg2rad(T(2));

  /// The thresholds and lifetimes depend on the application (how much iron, how long a
  /// disturbance lasts): the filter's advanced parameters.
  struct Params {
    bool rejection = true;             ///< false: learn the reference, reject nothing
    T norm_threshold = T(0.1);         ///< relative departure of |h| that is a disturbance
    T dip_threshold = deg2rad(T(10));  ///< departure of the dip that is one [rad]
    T new_field_time = T(20);          ///< a steady new field seen turning is accepted [s]
    T max_reject_time = T(60);         ///< no disturbance is rejected longer [s]
  };
  struct Coefficients {
    T k_ref = T(0), k_warm = T(0), k_cur = T(0);  ///< low-pass gains for the period
  };
  struct State {
    bool known = false;
    T ref_norm = T(0), ref_sin_dip = T(0);  ///< the reference: |h| (input unit), sin(dip)
    T cur_norm = T(0), cur_sin_dip = T(0);  ///< the low-passed current field
    T cand_norm = T(0), cand_sin_dip = T(0), cand_time = T(0);
    T elapsed = T(0), clean_time = T(0), reject_time = T(0);
    bool restart_current = false;  ///< the current field starts again from the next sample
  };
  struct Decision {
    bool disturbed = false;  ///< do not fuse this sample
    bool new_field = false;  ///< a new reference was accepted on this sample
  };

  static Coefficients setup(T dt) {
    return {T(1) - fmath::exp(-dt / kRefTau), T(1) - fmath::exp(-dt / kWarmupRefTau),
            T(1) - fmath::exp(-dt / kCurrentTau)};
  }

  /// The attitude is lost (a long gap, a blind gyro): the low-passed current field, held in n
  /// with the old attitude, starts again from the next sample, and the field is fused only once
  /// it has been clean for kCleanTime, as after a disturbance: what the field was doing over the
  /// gap is unknown, and a field re-acquired at once would be believed whatever it is.
  static void forget(State& s) {
    s.restart_current = s.known;
    if (s.elapsed >= kWarmupTime) s.clean_time = T(0);
  }

  /// True when the norm departs from the reference's ref_n.
  static bool normDeparts(const Params& p, T norm, T ref_n) {
    return std::fabs(norm - ref_n) > p.norm_threshold * ref_n;
  }
  /// True when the dip (its sine) departs from the reference's ref_s; tilt_sigma [rad], the
  /// filter's tilt uncertainty, widens the band (the dip is measured with that tilt).
  static bool dipDeparts(const Params& p, T sin_dip, T ref_s, T tilt_sigma = T(0)) {
    const T cos_dip = std::max(kMinCosDip, std::sqrt(std::max(T(0), T(1) - ref_s * ref_s)));
    return std::fabs(sin_dip - ref_s) >
           (p.dip_threshold + kTiltSigmas * std::min(tilt_sigma, kMaxTiltSigma)) * cos_dip;
  }
  /// True when (norm, sin dip) departs from the reference (ref_n, ref_s).
  static bool departs(const Params& p, T norm, T sin_dip, T ref_n, T ref_s, T tilt_sigma = T(0)) {
    return normDeparts(p, norm, ref_n) || dipDeparts(p, sin_dip, ref_s, tilt_sigma);
  }

  /// h_n: the field in n (any unit); rate [rad/s]: |w| of the body; tilt_sigma [rad]; dt [s].
  AZIMUTH_INLINE static Decision update(const Params& p, const Coefficients& c, State& s,
                                        const Vec3<T>& h_n, T rate, T tilt_sigma, T dt) {
    Decision d;
    const T norm = h_n.norm();
    if (!(norm > T(0))) {
      d.disturbed = true;
      return d;
    }
    const T sin_dip = h_n.z() / norm;
    if (!s.known) {
      s.ref_norm = s.cur_norm = s.cand_norm = norm;
      s.ref_sin_dip = s.cur_sin_dip = s.cand_sin_dip = sin_dip;
      s.known = true;
    }
    if (s.restart_current) {
      s.cur_norm = norm;
      s.cur_sin_dip = sin_dip;
      s.restart_current = false;
    }
    s.cur_norm += c.k_cur * (norm - s.cur_norm);
    s.cur_sin_dip += c.k_cur * (sin_dip - s.cur_sin_dip);
    s.elapsed += dt;
    if (s.elapsed < kWarmupTime) {  // learn quickly, reject nothing
      s.ref_norm += c.k_warm * (s.cur_norm - s.ref_norm);
      s.ref_sin_dip += c.k_warm * (s.cur_sin_dip - s.ref_sin_dip);
      s.clean_time = kCleanTime;
      return d;
    }
    if (!p.rejection ||
        !departs(p, s.cur_norm, s.cur_sin_dip, s.ref_norm, s.ref_sin_dip, tilt_sigma)) {
      s.clean_time += dt;
      s.reject_time = T(0);
      s.cand_time = T(0);
      if (s.clean_time >= kCleanTime || !p.rejection) {
        s.ref_norm += c.k_ref * (s.cur_norm - s.ref_norm);
        s.ref_sin_dip += c.k_ref * (s.cur_sin_dip - s.ref_sin_dip);
        return d;
      }
      d.disturbed = true;  // still within the hold-off after a disturbance
      return d;
    }
    d.disturbed = true;
    s.clean_time = T(0);
    s.reject_time += dt;
    if (departs(p, s.cur_norm, s.cur_sin_dip, s.cand_norm, s.cand_sin_dip)) {
      s.cand_norm = s.cur_norm;
      s.cand_sin_dip = s.cur_sin_dip;
      s.cand_time = T(0);
    } else {
      s.cand_norm += c.k_ref * (s.cur_norm - s.cand_norm);
      s.cand_sin_dip += c.k_ref * (s.cur_sin_dip - s.cand_sin_dip);
      if (rate > kNewFieldMinRate) s.cand_time += dt;
    }
    if (s.cand_time >= p.new_field_time || s.reject_time >= p.max_reject_time) {
      s.ref_norm = s.cur_norm;
      s.ref_sin_dip = s.cur_sin_dip;
      s.reject_time = s.cand_time = T(0);
      s.clean_time = kCleanTime;
      d.disturbed = false;
      d.new_field = true;
    }
    return d;
  }
};

}  // namespace azimuth::parts
