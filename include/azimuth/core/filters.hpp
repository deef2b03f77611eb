// All orientation filters of the core. Each follows the interface of filters/filter_base.hpp.
#pragma once

#include "azimuth/core/filters/complementary.hpp"
#include "azimuth/core/filters/ekf.hpp"
#include "azimuth/core/filters/madgwick.hpp"
#include "azimuth/core/filters/mahony.hpp"
#include "azimuth/core/filters/paper_qkf.hpp"
#include "azimuth/core/filters/qkf.hpp"

namespace azimuth {
static_assert(isOrientationFilter<PaperQkf<float>>::value &&
              isOrientationFilter<PaperQkf<double>>::value);
static_assert(isOrientationFilter<Ekf<float>>::value && isOrientationFilter<Ekf<double>>::value);
static_assert(isOrientationFilter<Complementary<float>>::value);
static_assert(isOrientationFilter<Madgwick<float>>::value);
static_assert(isOrientationFilter<Mahony<float>>::value);
static_assert(isOrientationFilter<Qkf<float>>::value);
}  // namespace azimuth
