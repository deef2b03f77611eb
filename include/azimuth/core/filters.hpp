// All orientation filters of the core. Each follows the interface of filter_common.hpp.
#pragma once

#include "azimuth/core/adaptive_qkf.hpp"
#include "azimuth/core/complementary.hpp"
#include "azimuth/core/ekf.hpp"
#include "azimuth/core/madgwick.hpp"
#include "azimuth/core/mahony.hpp"
#include "azimuth/core/qkf.hpp"

namespace azimuth {
static_assert(isOrientationFilter<Qkf<float>>::value && isOrientationFilter<Qkf<double>>::value);
static_assert(isOrientationFilter<Ekf<float>>::value && isOrientationFilter<Ekf<double>>::value);
static_assert(isOrientationFilter<Complementary<float>>::value);
static_assert(isOrientationFilter<Madgwick<float>>::value);
static_assert(isOrientationFilter<Mahony<float>>::value);
static_assert(isOrientationFilter<AdaptiveQkf<float>>::value);
}  // namespace azimuth
