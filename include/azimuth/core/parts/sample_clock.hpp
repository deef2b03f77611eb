// The sample clock (heap-free): which dt are usable, the running nominal period, gaps, and when
// a filter's rate-dependent coefficients must be recomputed.
//   - dt is refused (not finite, <= DtLimits::kMin, or > DtLimits::kMax): no prediction with it;
//   - the nominal period follows the accepted dt slowly (jitter averages out); a dt outside the
//     band kBand either side is not averaged in, and when the period really changes (kRetuneSamples
//     in a row outside the band) the nominal period restarts from the new dt;
//   - a gap is a dt above kGapFactor times the nominal period: samples were lost. Up to
//     kBridgeFactor periods it is bridged (the rotation over it taken from the rates at its
//     ends); a longer one leaves the motion over it unknown.
//   - a logger that delivers its samples in bursts stamps them as they arrive: a long stall, then
//     samples a fraction of a period apart, while the sensor sampled at its rate. A stall longer
//     than kBridgeFactor periods is therefore held as `lag` (the sample integrated over one
//     period) until the next samples tell: faster than the rate, they make the lag up (each
//     integrated over a period again); at the rate, the lag that is left, if more than
//     kGapFactor periods, was a gap, and is reported as `unseen` on that sample.
//   - coefficients are due when the nominal period has moved more than kCoefficientTolerance
//     (relative) since they were last computed.
#pragma once

#include <cmath>

#include "azimuth/core/limits.hpp"

namespace azimuth::parts {

template <typename T>
struct SampleClock {
  static constexpr T kGapFactor = T(3);
  static constexpr T kBridgeFactor = T(10);
  static constexpr T kBand = T(1.5);
  /// Weight of one accepted dt in the nominal period.
  static constexpr T kAveraging = T(0.01);
  static constexpr int kRetuneSamples = 50;
  static constexpr T kCoefficientTolerance = T(0.05);

  struct State {
    T nominal = T(0);         ///< running nominal period [s], 0 until the first usable dt
    T coefficient_dt = T(0);  ///< the period the coefficients were computed for [s]
    T lag = T(0);             ///< stamp time of a stall not yet accounted for by samples [s]
    T last_gap = T(0);        ///< length of the last gap reported [s]
    int outside = 0;
  };
  struct Decision {
    bool valid = false;   ///< dt usable for a prediction
    bool gap = false;     ///< samples were lost before this one (bridged, or unseen > 0)
    bool retune = false;  ///< recompute the rate-dependent coefficients (for s.nominal) now
    T step = T(0);        ///< the time to integrate this sample over [s]
    T unseen = T(0);      ///< a gap before this sample whose motion is unknown [s] (0: none)
  };

  AZIMUTH_INLINE static Decision update(State& s, T dt) {
    Decision d;
    if (!std::isfinite(dt) || !(dt > DtLimits<T>::kMin) || dt > DtLimits<T>::kMax) return d;
    d.valid = true;
    d.step = dt;
    if (s.nominal > T(0) && !stamps(s, dt, d)) return d;
    if (!(s.nominal > T(0))) {
      s.nominal = dt;
    } else if (dt < s.nominal * kBand && dt * kBand > s.nominal) {
      s.nominal += kAveraging * (dt - s.nominal);
      s.outside = 0;
    } else if (++s.outside >= kRetuneSamples) {  // the rate itself has changed
      s.nominal = dt;
      s.outside = 0;
    } else if (dt > kGapFactor * s.nominal) {
      d.gap = true;  // bridged (dt <= kBridgeFactor periods)
      s.last_gap = dt - s.nominal;
    }
    if (!(s.coefficient_dt > T(0)) ||
        std::fabs(s.nominal - s.coefficient_dt) > kCoefficientTolerance * s.coefficient_dt) {
      s.coefficient_dt = s.nominal;
      d.retune = true;
    }
    return d;
  }

 private:
  /// Stalls and bursts (see the top of the file). False when the sample is fully accounted for
  /// (a stall held, or a burst sample making the lag up): the nominal period is not touched.
  static bool stamps(State& s, T dt, Decision& d) {
    const T period = s.nominal;
    if (dt > kBridgeFactor * period) {
      s.lag += dt - period;
      d.step = period;
      return false;
    }
    if (s.lag > T(0) && dt * kBand < period) {
      const T made_up = std::min(s.lag, period - dt);
      s.lag -= made_up;
      d.step = dt + made_up;
      return false;
    }
    if (s.lag > kGapFactor * period) {  // not made up: lost
      d.gap = true;
      d.unseen = s.lag;
      s.last_gap = s.lag;
    }
    s.lag = T(0);  // (what is left of a few periods is the stamps' jitter)
    return true;
  }
};

}  // namespace azimuth::parts
