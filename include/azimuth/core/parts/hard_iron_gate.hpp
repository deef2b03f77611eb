// The hard-iron decision (heap-free): whether a magnet is attached to the sensor, and the offset
// to subtract. The raw field (offset not subtracted) is low-passed like the reference's current
// field and tested against the learnt norm, and its dip too while the tilt is sure (an error of
// the attitude must not pass for a magnet). The online sphere fit (hard_iron.hpp, memory
// kFitTau) runs on every field sample; its offset is subtracted when the fit is sound (offset
// sigma, residual and the radius's departure from the learnt norm below kMaxSigma, kMaxResidual
// and kRadiusTolerance, relative to the norm) and either the raw field fails the test or the
// offset is significant (above kMinOffset) with a disturbance seen within kSuspectTime. It is
// dropped when the corrected field fails the test while the raw one passes: the magnet is gone.
// Nothing is decided while the reference is warming up (corrupt first samples are not a magnet).
#pragma once

#include "azimuth/core/parts/hard_iron.hpp"
#include "azimuth/core/parts/mag_reference.hpp"

namespace azimuth::parts {

template <typename T>
struct HardIronGate {
  /// Memory of the hard-iron sphere fit [s].
  static constexpr T kFitTau = T(5);
  static constexpr T kMaxSigma = T(0.011);
  static constexpr T kMaxResidual = T(0.045);
  static constexpr T kRadiusTolerance = T(0.05);
  /// An offset this large (relative to the field) from a sound fit is subtracted, within
  /// kSuspectTime [s] of a disturbance.
  static constexpr T kMinOffset = T(0.05);
  static constexpr T kSuspectTime = T(60);
  /// The dip tells of a magnet only while the tilt's sigma is below this [rad].
  static constexpr T kMaxTiltSigma = deg2rad(T(1));

  struct State {
    HardIronEstimator<T> fit;
    Vec3<T> offset_b = Vec3<T>::Zero();  ///< offset in use [input unit]
    bool in_use = false;
    T raw_norm = T(0), raw_sin_dip = T(0);  ///< low-passed raw field
    T raw_clean_time = T(0);
    T raw_disturbed_age = T(1e30);  ///< time since the field last failed a test [s]
  };

  /// h_raw: the interval's mean field in n, offset not subtracted; mag_b the last field sample
  /// (body frame); ref the magnetic reference, k_cur its current-field gain; corrected_disturbed:
  /// the field with the offset subtracted failed the reference test on this interval,
  /// was_disturbed: on the last one; tilt_sigma [rad]; dt [s].
  AZIMUTH_INLINE static void update(State& s, const typename MagReference<T>::Params& ref_p,
                                    const typename MagReference<T>::State& ref, T k_cur,
                                    const Vec3<T>& h_raw, const Vec3<T>& mag_b,
                                    bool corrected_disturbed, bool was_disturbed, T tilt_sigma,
                                    T dt) {
    if (!ref.known) return;
    const T rn = h_raw.norm();
    if (!(s.raw_norm > T(0))) {
      s.raw_norm = rn;
      s.raw_sin_dip = h_raw.z() / rn;
    }
    s.raw_norm += k_cur * (rn - s.raw_norm);
    s.raw_sin_dip += k_cur * (h_raw.z() / rn - s.raw_sin_dip);
    const T n = ref.ref_norm;
    // While the reference is still being learnt (its warm-up) a raw field off it is no evidence
    // of a magnet: the first samples may be corrupt, and the reference learns from them.
    const bool warming_up = ref.elapsed < MagReference<T>::kWarmupTime;
    const bool raw_disturbed =
        !warming_up && (MagReference<T>::normDeparts(ref_p, s.raw_norm, n) ||
                        (tilt_sigma < kMaxTiltSigma &&
                         MagReference<T>::dipDeparts(ref_p, s.raw_sin_dip, ref.ref_sin_dip)));
    // A magnet arriving after a clean spell longer than the fit's memory: fit anew.
    if (raw_disturbed && !s.in_use && s.raw_clean_time > kFitTau) s.fit.reset();
    s.fit.setScale(n);
    s.fit.update(mag_b, kFitTau, dt);
    if (warming_up) return;
    s.raw_clean_time = raw_disturbed ? T(0) : s.raw_clean_time + dt;
    s.raw_disturbed_age = raw_disturbed || was_disturbed ? T(0) : s.raw_disturbed_age + dt;
    const auto f = s.fit.fit();
    const bool fit_ok = f.offset_sigma < kMaxSigma * n && f.residual_rms < kMaxResidual * n &&
                        std::fabs(f.radius - n) < kRadiusTolerance * n;
    // A significant offset of a sound fit, once the field has been disturbed lately, is a magnet,
    // whether or not it keeps the field out of the reference's band (a small one does not, and
    // the reference would learn it).
    const bool significant =
        f.offset_b.norm() > kMinOffset * n && s.raw_disturbed_age < kSuspectTime;
    if (s.in_use && corrected_disturbed && !raw_disturbed) {
      s.in_use = false;  // the magnet is gone
      s.offset_b.setZero();
    } else if (fit_ok && (s.in_use || raw_disturbed || significant)) {
      s.offset_b = f.offset_b;
      s.in_use = true;
    }
  }
};

}  // namespace azimuth::parts
