// What every filter of the core accepts as a sample (heap-free): the physically possible
// readings and the usable sample periods. Beyond them a sample is flagged (status.hpp), never fused.
#pragma once

namespace azimuth {

/// Largest readings a filter accepts as real: beyond them a sample is implausible.
template <typename T>
struct PlausibleLimits {
  static constexpr T kMaxGyr = T(100);          ///< [rad/s] (5700 deg/s, above any MEMS range)
  static constexpr T kMaxAcc = T(50 * 9.80665);  ///< [m/s^2] (50 g)
  /// |mag| beyond this multiple of the learnt field norm.
  static constexpr T kMaxMagFactor = T(100);
};

/// Shortest and longest dt [s] a filter predicts over: below, zero and subnormal periods (which
/// would make covariances 0 / 0); above, a gap too long to integrate a gyro reading over (the
/// default filter re-acquires its attitude instead).
template <typename T>
struct DtLimits {
  static constexpr T kMin = T(1e-6);
  static constexpr T kMax = T(5);
};

}  // namespace azimuth
