// What a sample leaves unknown of the rotation (heap-free). While the gyro is clipped or missing
// ("blind"), the rate is wrong by up to blind_rate for the whole stretch: an error that accumulates
// linearly (variance (blind_rate T)^2 after T), not as noise. Over a gap of length dt the rate is
// unknown by kUnknownRate and |w|. Either adds to the attitude variance; once the attitude may be
// off by more than kRestartAngle the tilt low-pass, which holds the specific force in a frame no
// longer known, must start again (when the gyro sees again).
#pragma once

#include "azimuth/core/math/types.hpp"

namespace azimuth::parts {

template <typename T>
struct UnseenRotation {
  /// Rate uncertainty over a gap or a gyro dropout [rad/s] (hand-held motion), on top of |w|.
  static constexpr T kUnknownRate = T(1);
  /// An attitude possibly off by more than this [rad] restarts the tilt low-pass.
  static constexpr T kRestartAngle = deg2rad(T(3));
  /// How long a rate keeps [s]: hand-held and body motion reverses within a fraction of a second,
  /// so the rotation a rate predicts over a gap of length T is that of tau (1 - exp(-T / tau)),
  /// the mean of a rate that decorrelates with this time constant.
  static constexpr T kRateMemory = T(0.3);

  /// The time over which a gap's bracketing rate is integrated [s] (about T for T << tau).
  static T rotationTime(T gap) { return kRateMemory * (T(1) - fmath::exp(-gap / kRateMemory)); }

  struct State {
    T blind_time = T(0);   ///< length of the current stretch with the gyro clipped or missing [s]
    T blind_rate2 = T(0);  ///< the rate's uncertainty over it [rad^2/s^2]
    bool restart_pending = false;  ///< restart the tilt low-pass when the gyro sees again
  };
  struct Decision {
    T extra_var = T(0);    ///< attitude variance this sample adds [rad^2]
    bool blind = false;    ///< the sample's rotation is not seen (blind or a gap)
    bool restart = false;  ///< restart the tilt low-pass now
  };

  /// blind: the gyro is clipped or missing on this sample, blind_rate2 [rad^2/s^2] the square of
  /// the rate's possible error then; gap: dt [s] spans lost samples; w2 = |w|^2 [rad^2/s^2].
  AZIMUTH_INLINE static Decision update(State& s, bool blind, T blind_rate2, bool gap, T w2, T dt) {
    Decision d;
    if (blind) {
      s.blind_rate2 = std::max(s.blind_rate2, blind_rate2);
      const T t1 = s.blind_time + dt;
      d.extra_var += s.blind_rate2 * (t1 * t1 - s.blind_time * s.blind_time);
      s.blind_time = t1;
      d.blind = true;
      if (s.blind_rate2 * t1 * t1 > kRestartAngle * kRestartAngle) s.restart_pending = true;
    } else {
      s.blind_time = s.blind_rate2 = T(0);
      // The gyro sees again: the low-pass starts over once, in the frame the attitude has now.
      if (s.restart_pending) d.restart = true;
      s.restart_pending = false;
    }
    if (gap) {
      const T gap_var = (kUnknownRate * kUnknownRate + w2) * dt * dt;
      d.extra_var += gap_var;
      d.blind = true;
      if (gap_var > kRestartAngle * kRestartAngle) d.restart = true;
    }
    return d;
  }
};

}  // namespace azimuth::parts
