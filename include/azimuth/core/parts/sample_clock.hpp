// The sample clock (heap-free): which dt are usable, the running nominal period, gaps, and when
// a filter's rate-dependent coefficients must be recomputed.
//   - dt is refused (not finite, <= DtLimits::kMin, or > DtLimits::kMax): no prediction with it;
//   - the nominal period follows the accepted dt slowly (jitter averages out); a dt outside the
//     band kBand either side is not averaged in, and when the period really changes (kRetuneSamples
//     in a row outside the band) the nominal period restarts from the new dt;
//   - a gap is a dt above kGapFactor times the nominal period: samples were lost;
//   - coefficients are due when the nominal period has moved more than kCoefficientTolerance
//     (relative) since they were last computed.
#pragma once

#include <cmath>

#include "azimuth/core/limits.hpp"

namespace azimuth::parts {

template <typename T>
struct SampleClock {
  static constexpr T kGapFactor = T(3);
  static constexpr T kBand = T(1.5);
  /// Weight of one accepted dt in the nominal period.
  static constexpr T kAveraging = T(0.01);
  static constexpr int kRetuneSamples = 50;
  static constexpr T kCoefficientTolerance = T(0.05);

  struct State {
    T nominal = T(0);         ///< running nominal period [s], 0 until the first usable dt
    T coefficient_dt = T(0);  ///< the period the coefficients were computed for [s]
    int outside = 0;
  };
  struct Decision {
    bool valid = false;   ///< dt usable for a prediction
    bool gap = false;     ///< dt well above the nominal period (samples lost)
    bool retune = false;  ///< recompute the rate-dependent coefficients (for s.nominal) now
  };

  AZIMUTH_INLINE static Decision update(State& s, T dt) {
    Decision d;
    if (!std::isfinite(dt) || !(dt > DtLimits<T>::kMin) || dt > DtLimits<T>::kMax) return d;
    d.valid = true;
    if (!(s.nominal > T(0))) {
      s.nominal = dt;
    } else if (dt < s.nominal * kBand && dt * kBand > s.nominal) {
      s.nominal += kAveraging * (dt - s.nominal);
      s.outside = 0;
    } else if (++s.outside >= kRetuneSamples) {  // the rate itself has changed
      s.nominal = dt;
      s.outside = 0;
    } else {
      d.gap = dt > kGapFactor * s.nominal;
    }
    if (!(s.coefficient_dt > T(0)) ||
        std::fabs(s.nominal - s.coefficient_dt) > kCoefficientTolerance * s.coefficient_dt) {
      s.coefficient_dt = s.nominal;
      d.retune = true;
    }
    return d;
  }
};

}  // namespace azimuth::parts
