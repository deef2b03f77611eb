// Gyroscope saturation (heap-free). A clipped gyro reads its range, not the rate: the attitude it
// integrates is wrong by the unknown excess. Detected from the stated range when one is given,
// else from plateaus: the same reading on one axis kPlateauSamples times in a row, at a rate of at
// least kPlateauMinRate and at the largest magnitude seen so far. A quantised gyro also repeats
// its reading at the turning point of a smooth motion, but at a different level each time; a
// clipped one repeats exactly the same level, its range, so the range is learnt once
// kPlateauEvents separate plateaus have had the same level. While saturated the filter distrusts
// the gyro (its attitude variance grows with the possible excess).
#pragma once

#include <cmath>

#include "azimuth/core/math/types.hpp"

namespace azimuth::parts {

template <typename T>
struct GyroSaturation {
  /// A reading within this fraction of the range counts as clipped.
  static constexpr T kRangeFraction = T(0.995);
  /// Consecutive equal readings that make a plateau.
  static constexpr int kPlateauSamples = 4;
  /// Lowest rate a plateau is looked for at [rad/s] (115 deg/s, below the smallest common range).
  static constexpr T kPlateauMinRate = T(2);
  /// Plateaus at one level that make it the range.
  static constexpr int kPlateauEvents = 3;
  /// Relative difference within which two plateau levels are the same.
  static constexpr T kLevelTolerance = T(1e-6);

  struct Params {
    T range = T(0);  ///< stated range [rad/s]; 0 = unknown (plateau detection)
  };
  struct State {
    T learnt_range = T(0);  ///< [rad/s], 0 until plateaus at one level were seen
    T max_seen = T(0);      ///< largest |reading| so far [rad/s]
    T level = T(0);         ///< level of the last plateau [rad/s]
    int events = 0;         ///< plateaus seen at that level
    Vec3<T> last = Vec3<T>::Zero();
    int run[3] = {0, 0, 0};
  };

  /// True when this reading is clipped on any axis.
  AZIMUTH_INLINE static bool update(const Params& p, State& s, const Vec3<T>& gyr_b) {
    bool saturated = false;
    for (int i = 0; i < 3; ++i) {
      const T v = std::fabs(gyr_b(i));
      s.max_seen = std::max(s.max_seen, v);
      s.run[i] = (gyr_b(i) == s.last(i) && v >= kPlateauMinRate) ? s.run[i] + 1 : 0;
      if (!(p.range > T(0)) && !(s.learnt_range > T(0)) && s.run[i] + 1 == kPlateauSamples &&
          v >= s.max_seen * (T(1) - kLevelTolerance)) {
        if (std::fabs(v - s.level) <= kLevelTolerance * v) {
          if (++s.events >= kPlateauEvents) s.learnt_range = v;
        } else {
          s.level = v;
          s.events = 1;
        }
      }
      const T range = p.range > T(0) ? p.range : s.learnt_range;
      if (range > T(0) && v >= kRangeFraction * range) saturated = true;
    }
    s.last = gyr_b;
    return saturated;
  }
};

}  // namespace azimuth::parts
