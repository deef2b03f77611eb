// The page of `azimuth calibrate noise --page FILE` (host side): the Allan deviation of each axis
// on log-log axes with the fitted model and its three terms, and the table of the fits.
#pragma once

#include <string>

#include "azimuth/calib/allan.hpp"

namespace azimuth::eval {

/// A standalone HTML page (inline SVG, no scripts) for `c`, recorded from `source`.
std::string noisePage(const calib::NoiseCalibration& c, const std::string& source);

}  // namespace azimuth::eval
