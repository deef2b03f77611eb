// Per-sample status flags shared by every filter (a bit set, as in x-io Fusion's flags).
#pragma once

#include <cstdint>

namespace azimuth {

enum StatusFlag : std::uint32_t {
  kStatusInitialised = 1u << 0,      ///< this sample (re)initialised the attitude from acc (+ mag)
  kStatusNotInitialised = 1u << 1,   ///< no valid attitude yet; outputs are not meaningful
  kStatusGyrMissing = 1u << 2,       ///< gyro sample NaN: predicted with zero rate
  kStatusAccMissing = 1u << 3,       ///< accelerometer sample NaN: prediction only
  kStatusMagMissing = 1u << 4,       ///< magnetometer sample NaN: tilt-only update
  kStatusAccUnusable = 1u << 5,      ///< |acc| ~ 0 (free fall): not fused
  kStatusMagUnusable = 1u << 6,      ///< field without a horizontal component: not fused
  kStatusTiltUpdate = 1u << 7,       ///< the accelerometer was fused
  kStatusHeadingUpdate = 1u << 8,    ///< the magnetometer was fused
  kStatusBadDt = 1u << 9,            ///< dt negative or not finite: no prediction
  kStatusHeadingUnknown = 1u << 10,  ///< no magnetometer fused yet: heading is arbitrary
  kStatusNumericalError = 1u << 11,  ///< innovation covariance not positive definite: not fused
};

}  // namespace azimuth
