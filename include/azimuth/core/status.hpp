// Per-sample status flags shared by every filter (a bit set, as in x-io Fusion's flags). Bits
// 12 and up are set only by the filters that make the decision they name (the default filter).
#pragma once

#include <cstdint>

namespace azimuth {

enum StatusFlag : std::uint32_t {
  kStatusInitialised = 1u << 0,      ///< this sample (re)initialised the attitude from acc (+ mag)
  kStatusNotInitialised = 1u << 1,   ///< no valid attitude yet; outputs are not meaningful
  kStatusGyrMissing = 1u << 2,       ///< gyro sample NaN or implausible: not integrated as read
  kStatusAccMissing = 1u << 3,       ///< accelerometer sample NaN or implausible: not fused
  kStatusMagMissing = 1u << 4,       ///< magnetometer sample NaN or implausible: tilt-only update
  kStatusAccUnusable = 1u << 5,      ///< |acc| ~ 0 (free fall): not fused
  kStatusMagUnusable = 1u << 6,      ///< field without a horizontal component: not fused
  kStatusTiltUpdate = 1u << 7,       ///< the accelerometer was fused
  kStatusHeadingUpdate = 1u << 8,    ///< the magnetometer was fused
  kStatusBadDt = 1u << 9,            ///< dt not finite, not positive or too long: no prediction
  kStatusHeadingUnknown = 1u << 10,  ///< no magnetometer fused yet: heading is arbitrary
  kStatusNumericalError = 1u << 11,  ///< a covariance lost positive definiteness: not fused / reset
  kStatusRest = 1u << 12,            ///< rest detected: the gyro bias is measured
  kStatusAccRejected = 1u << 13,     ///< accelerometer down-weighted > 10x (sustained acceleration)
  kStatusMagRejected = 1u << 14,     ///< magnetometer rejected (field disturbed)
  kStatusMagNewField = 1u << 15,     ///< a new magnetic field was accepted as reference
  kStatusHardIron = 1u << 16,        ///< a hard-iron offset (a magnet on the sensor) is subtracted
  kStatusGap = 1u << 17,             ///< samples were lost before this one (dt >> nominal period)
  kStatusGyrSaturated = 1u << 18,    ///< the gyro reading is clipped at its range
  kStatusImplausible = 1u << 19,     ///< a reading beyond the physically possible was refused
  kStatusTiltReacquired = 1u << 20,  ///< the tilt was forgotten and is re-acquired
  kStatusHeadingReacquired = 1u << 21,  ///< the heading was forgotten and is re-acquired
};

/// Largest readings a filter accepts as real: beyond them a sample is implausible.
template <typename T>
struct PlausibleLimits {
  static constexpr T kMaxGyr = T(100);          ///< [rad/s] (5700 deg/s, above any MEMS range)
  static constexpr T kMaxAcc = T(50 * 9.80665);  ///< [m/s^2] (50 g)
  /// |mag| beyond this multiple of the learnt field norm.
  static constexpr T kMaxMagFactor = T(100);
};

}  // namespace azimuth
